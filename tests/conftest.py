"""Shared test set-up: plots render off-screen, and a tiny fake environment."""

import matplotlib

matplotlib.use("Agg")
