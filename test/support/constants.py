"""Constants the test files share: units, the repository's paths, the shipped config, buildings.

One definition each: no test file defines ``NS`` or a building of its own, nor reads the
config YAML by itself.
"""

from pathlib import Path

from lift_kinematics.plan.floors import Floors
from lift_kinematics.plan.journey import LiftLimits
import yaml

NS = 1_000_000_000  # ns per s
# The limits of the paper's worked example (section 3.3): v 2.5 m/s, a 1 m/s^2, j 2 m/s^3.
PAPER_LIMITS = LiftLimits(max_velocity=2.5, max_acceleration=1.0, max_jerk=2.0)

REPO = Path(__file__).resolve().parents[2]
# The golden bag (journeys.json and goals.json beside it: what it was recorded from).
GOLDEN = REPO / 'test' / 'golden' / 'lift_kinematics_golden'
CONFIG = REPO / 'config' / 'lift_kinematics.yaml'
# The node's defaults as the YAML gives them, read independently of the node's own table.
CONFIG_VALUES = yaml.safe_load(CONFIG.read_text())['/**']['ros__parameters']
# Where the shipped config's car rests at start-up: its initial floor's height (m).
INITIAL_POSITION = CONFIG_VALUES['floor_heights'][
    CONFIG_VALUES['floor_names'].index(CONFIG_VALUES['initial_floor'])]
# The config YAML's values for a car with no floors (an unbounded shaft, at rest at 0 m), for
# tests whose journeys would leave the YAML's building (a params file of its own: see conftest).
NO_FLOORS_VALUES = {**CONFIG_VALUES, 'floor_names': [], 'floor_heights': [], 'initial_floor': ''}

# The buildings of the tests, all one table: the shipped config's (B1 to 10, -4.0 to 36.0 m)
# and the floors of its bottom.
CONFIG_BUILDING = Floors(CONFIG_VALUES['floor_names'], CONFIG_VALUES['floor_heights'])
FIVE_FLOORS = Floors(CONFIG_VALUES['floor_names'][:5], CONFIG_VALUES['floor_heights'][:5])  # B1-3
SEVEN_FLOORS = Floors(CONFIG_VALUES['floor_names'][:7], CONFIG_VALUES['floor_heights'][:7])  # B1-5

# The Open-RMF note's type hashes (RIHS01) of RMF's lift messages.
NOTE_HASHES = {
    'LiftState': 'RIHS01_ce0553cd08eeeb321bdae554efdb6d2ebb2be9755df2e34895cbef55b51f4c06',
    'LiftRequest': 'RIHS01_e8f1e0aa4d172703d0d7840c1876448c6c5d75ab58955faf7de7dddc17c096ac',
}
