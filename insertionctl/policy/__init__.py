"""Policies that drive the cell: the oracle here; learned Delta / Relation policies later."""
