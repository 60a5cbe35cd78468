# The individual-behaviour layer of the shipped baseline controller (paper sections 3 and 5): the
# core (core.yaml: basic behaviours, navigation and docking submissions, the missions Freight
# Reception, Battery charging and Standby) plus the mission Dispatching objects
# (missions/dispatching_objects.yaml). Each mission beyond the core is a file of its own that
# extends the one before it; missions/relocating_objects.yaml (paper 5.3) extends this file.
# To change a behaviour's parameters, edit core.yaml or write a file that `extends:` this one.
extends: missions/dispatching_objects.yaml
name: baseline-warehouse
description: >
  Displacement to site, collision avoidance and landmark following fused by a composition
  table in every navigation submission; heading alignment and a slow approach fused for
  docking; fatigue gets robots out of non-progressing displacements.
