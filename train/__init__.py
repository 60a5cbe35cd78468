"""The ``hhamr`` command line: train, evaluate, run episodes, benchmark."""
