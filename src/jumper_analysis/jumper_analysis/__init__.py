"""jumper_analysis: contact force, liftoff, jump height, reports, sweeps, bags and plots."""
