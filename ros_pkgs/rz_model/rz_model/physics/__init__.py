"""The corner's physics: the two-mass model and its dynamics (eqs 1-5, 17-18), terrain, plant,
sensors, scenarios and the inverse dynamics (eqs 14-16, 19-20).
"""
