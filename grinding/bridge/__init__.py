"""The same controller driving a robot over LCM: the message types, the buses,
and the blocks of the two sides (robot: StatusSender, CommandReceiver, RobotWatchdog;
controller: StatusReceiver, ControllerWatchdog, CommandSender), wired by ``wiring``."""
