"""Policy networks: the KAN actor with an embedded prior policy (KbDDPG, Sec 3.5)."""

from .kan_prior import LeanKAN, build_prior_kan, parse_prior

__all__ = ["LeanKAN", "build_prior_kan", "parse_prior"]
