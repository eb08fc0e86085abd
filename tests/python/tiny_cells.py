"""The smallest cells the tests run, shared by the test files that run them (flags of
scenarios/split_bottom.py and scenarios/liggghts/split_bottom_liggghts.py)."""

# The smoke preset cut to 60 mobile particles and 0.03 s of shear, checkpoints every 0.01 s.
SPLIT_BOTTOM_TINY = ["--preset", "smoke", "--n-particles", "60", "--settle-max-time", "0.12", "--t-end", "0.03",
                     "--t-avg-start", "0.01", "--avg-interval", "0.005", "--checkpoint-interval", "0.01", "--quiet",
                     "--threads", "1"]  # fmt: skip

# A 90° wedge of a small ring (R = 5/15/25 mm, 250 mobile particles) for the LIGGGHTS host: 0.1 s
# of shear at dt = 20 µs (the flags after a preset's; they override the documented ones).
LIGGGHTS_RING = ["--wedge", "90", "--r-inner", "0.005", "--r-split", "0.015", "--r-outer", "0.025", "--n-particles",
                 "250", "--settle-max-time", "0.4", "--dt", "2e-5", "--t-end", "0.1", "--t-avg-start", "0.04",
                 "--avg-interval", "0.005", "--quiet"]  # fmt: skip
