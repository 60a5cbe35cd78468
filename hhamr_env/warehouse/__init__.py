"""The warehouse environment, split by role (after Jumanji).

``types`` (enums, static map, events), ``scenario`` (YAML schema, loader, presets), ``world``
(scenario -> map and kernel parameters), ``generator`` (initial worlds), ``layout``
(observation and state layouts), ``_kernels`` (compiled dynamics and sensing), ``sensors``
(reference ray casting), ``core`` (the batched core) and ``env`` (PettingZoo APIs).
"""
