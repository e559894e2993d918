"""Policy networks: the KAN actor with an embedded prior policy (KbDDPG, Sec 3.5)."""

from .kan_prior import SPLINE_GRIDS, LeanKAN, build_prior_kan, parse_prior, stretch_angle_grids

__all__ = ["SPLINE_GRIDS", "LeanKAN", "build_prior_kan", "parse_prior", "stretch_angle_grids"]
