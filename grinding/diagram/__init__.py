"""The paper's Fig. 2 and Fig. 3 as one Diagram: the controller around the simulated world.

``controller`` assembles the controller's blocks from an operating point, ``closed_loop``
closes the loop around the world, ``telemetry`` logs, ``replacement`` puts the user's own
block in place of one, ``wiring`` leaves chosen connections open.
"""

from grinding.diagram.closed_loop import (Built, add_drive_stop, add_grinding_process,
                                          build_diagram, connect_controller, make_disturbance)
from grinding.diagram.controller import build_controller, make_trajectory
from grinding.diagram.replacement import check_replacement
from grinding.diagram.telemetry import (AT_UPDATE, MONITORED, WORLD_LOGGED, add_logger,
                                        monitored_port, read_log, telemetry_groups)
from grinding.diagram.wiring import open_wiring

__all__ = ["AT_UPDATE", "MONITORED", "WORLD_LOGGED", "Built", "add_drive_stop",
           "add_grinding_process", "add_logger", "build_controller", "build_diagram",
           "check_replacement", "connect_controller", "make_disturbance", "make_trajectory",
           "monitored_port", "open_wiring", "read_log", "telemetry_groups"]
