"""The ``collision`` block of the planar and the spatial plan reports
(rsplan.planners.collision_stage: what a plan keeps clear and what its path's clearance is)."""
from __future__ import annotations


def collision_report(cset, check, reroutes: int = 0, cells_removed: int = 0) -> dict | None:
    """The plan report's ``collision`` block: the pairs checked, those ruled out and why, the
    margin, and the path's clearance (None without a model that declares collision geoms)."""
    if cset is None or (not cset.pairs and not cset.ruled_out and cset.enabled):
        return None
    return {"enabled": bool(cset.enabled), "margin_m": float(cset.margin_m), "pairs_checked": cset.labels,
            "pairs_ruled_out": [{"pair": lab, "why": why} for lab, why in cset.ruled_out],
            "path": None if check is None else check.report(), "reroutes": int(reroutes),
            "cells_removed": int(cells_removed),
            "needed": bool(cset.pairs)}
