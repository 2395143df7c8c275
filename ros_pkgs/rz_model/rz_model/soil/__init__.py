"""The soil under the tire: Bekker sinkage of a flexible tire (eqs 6-9), Terzaghi bearing capacity
(eqs 10-11), traction (eqs 12-13) and the soil library (Table 2).
"""
