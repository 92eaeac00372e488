"""Verification: observed orders of the operators against manufactured solutions."""
