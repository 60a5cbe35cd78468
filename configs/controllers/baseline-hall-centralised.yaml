# The hall controller (baseline-hall.yaml) with the centralised coordination scheme
# (baseline/coordination-paper-hall-centralised.yaml): the bounded alternative of the replicated
# assignment for teams of hundreds of robots (docs/benchmarks.md, "Team throughput").
extends: baseline-hall.yaml
coordination: baseline/coordination-paper-hall-centralised.yaml
