"""Evidence fusion: Bayes (the paper's), Dempster-Shafer, HIMM, the ROS layer, and rules of other
packages behind one interface (``rules``)."""

from .bayes import logit, posterior, sequential_update
from . import rules
from .rules import RULES, FusionRule, get

rules.discover()  # rules of other installed packages (entry-point group ``sonargrid.fusion``)

__all__ = ["RULES", "FusionRule", "get", "logit", "posterior", "sequential_update"]
