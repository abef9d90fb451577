"""Figures of the study, drawn from the tables and stores alone (matplotlib/seaborn)."""
