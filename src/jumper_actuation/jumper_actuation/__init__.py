"""jumper_actuation: NiTi SMA laws (Eqs. 1-2), thermal transition, SMA drivers, sequencer."""
