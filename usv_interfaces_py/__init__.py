"""usv_interfaces_py: the one place that knows the wire formats (SPEC §3-4).

Modules: :mod:`.topics` (names, frames, types, QoS), :mod:`.convert` (message <->
numpy), :mod:`.markers`, :mod:`.diagnostics`, :mod:`.recording` (MCAP rosbag2
writer), :mod:`.bag` (reading bags back), :mod:`.recovery` (rebuilding a bag whose
recorder was killed), :mod:`.errors`.

Importing the package imports nothing from rclpy; :mod:`.convert` needs the
message packages (``nav_msgs`` ...), not an initialised rclpy.
"""
