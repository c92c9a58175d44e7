"""The Khepera garbage collector (Nolfi 1997; Téllez & Angulo 2008).

``params`` (KheperaParams, IR geometry), ``world`` (compiled sensing, gripper
and episode kernels), ``robot`` (the robot interface of docs/legged.md §1:
network, stages, evaluate, replay), ``draw`` (replay figures).
"""
