"""Evidence fusion. Bayes is the paper's; Dempster-Shafer or HIMM would sit beside it here."""

from .bayes import logit, posterior, sequential_update

__all__ = ["logit", "posterior", "sequential_update"]
