"""Parameters: the validated dataclasses, the ``ros__parameters`` reader with rcl's number rules,
and the sign conventions.
"""
