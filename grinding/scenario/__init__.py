"""The typed scenario: everything a run is built from, with the paper's scenario as defaults.

``schema`` and ``control`` hold the dataclasses (plain data: the cell and the task, the
controller and its safety layer), ``loader`` reads YAML into them (``load_scenario``),
``ranges`` checks each section as data (``check_ranges``), ``fields`` names fields by dotted
name, ``shipped`` finds the scenarios shipped with the package by name.
"""

from grinding.scenario.control import (Bridge, Controller, EdgeStop, Estimation, PlanClock,
                                      Safety, Supervisor, Wrist)
from grinding.scenario.errors import ScenarioError, require, show
from grinding.scenario.loader import load_scenario, parse_yaml, read_text, writable_dir, yaml_text
from grinding.scenario.ranges import check_ranges
from grinding.scenario.schema import (
    MESH_UNITS, PROJECT_ARM, PROJECT_ARM_Q0, Area, Arm, Contact, Disturbance, Encoders, Faults,
    ForceTorqueSensor, PlantConfig, Pose, Radars, Removal, Scenario, Sensors, Task, Wall)
from grinding.scenario.sensor_statistics import frozen_samples_needed

__all__ = ["MESH_UNITS", "PROJECT_ARM", "PROJECT_ARM_Q0", "Area", "Arm", "Bridge", "Contact",
           "Controller", "Disturbance", "EdgeStop", "Encoders", "Estimation", "Faults", "ForceTorqueSensor",
           "PlanClock", "PlantConfig", "Pose", "Radars", "Removal", "Safety", "Scenario", "ScenarioError",
           "Sensors", "Supervisor", "Task", "Wall", "Wrist", "check_ranges",
           "frozen_samples_needed", "load_scenario", "parse_yaml", "read_text", "require",
           "show", "writable_dir", "yaml_text"]
