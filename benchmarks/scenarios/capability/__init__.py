"""Capability-sweep configurations, installed as package data (fri_mpc.scenarios.capability)."""
