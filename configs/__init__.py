"""Example configurations, installed as package data (fri_mpc.configs): run one with ``fri-mpc run NAME``."""
