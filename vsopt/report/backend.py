"""The one place vsopt chooses matplotlib's backend: Agg (figures drawn to files; no display needed).

Every module that draws with matplotlib takes ``plt`` from here, so the backend is set once, before
pyplot is first imported by vsopt.
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # after the backend is chosen

__all__ = ["plt"]
