"""Continuum predictions of cohesive plane shear: velocity profiles and shear banding from a fitted law."""
