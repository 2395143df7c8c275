"""Estimation: R_z from the suspension travel as it arrives (estimators, the Kalman bank, fusion,
the input guard, the static load).
"""
