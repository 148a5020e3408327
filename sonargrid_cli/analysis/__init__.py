"""Analyses of sonar logs beyond mapping: per-sonar statistics (``sonargrid stats``)."""
