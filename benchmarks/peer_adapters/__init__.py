"""One adapter per peer library, each expressing our MPC problem in that library's terms.

:mod:`.sequence` records the closed-loop steps every solver is fed (ours
included); :mod:`.qpmpc_peer` and :mod:`.do_mpc_peer` are the two peers.
An adapter has ``step(Step) -> raw solution`` (the timed call) and
``solution(Step, raw) -> Solution`` (the plan in our units). How each one
writes the problem is in ``benchmarks/peers.py``'s docstring.
"""
