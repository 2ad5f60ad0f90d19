"""usv_tools: the tools that compose the planner and the simulator (SPEC §3, the top floor).

:mod:`.demo` (``usv_demo``: both nodes as processes on a scenario), :mod:`.bench`
(``usv_bench``: the paper's Table 1/2 comparison), :mod:`.replay` (``usv_replay``: a recorded
encounter played back into a fresh planner), :mod:`.bag_recover` (``usv_bag_recover``: a
killed recording made readable) and :mod:`.figures`. Nothing below imports this
package.
"""
