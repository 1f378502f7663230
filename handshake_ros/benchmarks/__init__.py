"""What `handshake bench` measures, one module per measured part: the ProMP, the IK, the
LSTM step, onset detection and the whole per-frame pipeline (with the reference approach
beside it)."""
