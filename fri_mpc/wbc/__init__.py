"""The whole-body controller: one torque-level QP per control step (tasks, contacts, formulation)."""
