"""Bring-up of the rz suite: the ``rz`` command, launch files and parameter files."""
