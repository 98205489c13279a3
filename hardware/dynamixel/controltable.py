"""The XM430-W350 control table (model 1020, Protocol 2.0), as data.

A Dynamixel is a little memory: every setting and every reading is a field at
a fixed address. The driver uses this table for addresses and sizes; the
emulator uses it for everything else (access, EEPROM or RAM, valid range,
factory default), so both agree by construction. Figures follow the ROBOTIS
e-Manual for the XM430-W350 (firmware 45+).

Surprises worth knowing:

- Addresses 0-63 are EEPROM and can only be written while torque is off
  (an access error otherwise); 64 and up is RAM and resets on reboot.
- Signed fields (currents, velocities, positions) are two's complement on the
  wire; :func:`to_signed` and :func:`to_unsigned` convert.
- Units: present current 2.69 mA, velocity 0.229 rev/min, profile
  acceleration 214.577 rev/min^2, position 1/4096 turn, return delay 2 us.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum, IntFlag

MODEL_NUMBER = 1020          # XM430-W350
FIRMWARE_VERSION = 48
TICKS_PER_TURN = 4096
CENTER_TICKS = 2048

# Unit of each register in SI, for the conversions of the servo map.
CURRENT_UNIT_A = 0.00269
VELOCITY_UNIT_RAD_S = 0.229 * 2.0 * math.pi / 60.0
ACCELERATION_UNIT_RAD_S2 = 214.577 * 2.0 * math.pi / 3600.0
POSITION_UNIT_RAD = 2.0 * math.pi / TICKS_PER_TURN
RETURN_DELAY_UNIT_S = 2e-6
BUS_WATCHDOG_UNIT_S = 0.020
# Output torque per ampere of current, from the e-Manual's stall figures at 12 V (4.1 N m at
# 2.3 A); the curve is close to linear below stall, which is where holding and weighing are.
TORQUE_PER_AMP = 4.1 / 2.3

EEPROM_END = 64              # addresses below this are EEPROM
TABLE_SIZE = 148             # the emulated table covers 0..147


class Instruction(IntEnum):
    PING = 0x01
    READ = 0x02
    WRITE = 0x03
    REG_WRITE = 0x04
    ACTION = 0x05
    FACTORY_RESET = 0x06
    REBOOT = 0x08
    CLEAR = 0x10
    STATUS = 0x55
    SYNC_READ = 0x82
    SYNC_WRITE = 0x83
    FAST_SYNC_READ = 0x8A
    BULK_READ = 0x92
    BULK_WRITE = 0x93
    FAST_BULK_READ = 0x9A


class StatusError(IntEnum):
    """The low 7 bits of a status packet's error byte."""

    NONE = 0
    RESULT_FAIL = 1
    INSTRUCTION = 2
    CRC = 3
    DATA_RANGE = 4
    DATA_LENGTH = 5
    DATA_LIMIT = 6
    ACCESS = 7


ALERT_BIT = 0x80             # error byte bit 7: a hardware error is latched, data still valid


class HardwareError(IntFlag):
    """Hardware Error Status (address 70) bits."""

    INPUT_VOLTAGE = 0x01
    OVERHEATING = 0x04
    MOTOR_ENCODER = 0x08
    ELECTRICAL_SHOCK = 0x10
    OVERLOAD = 0x20

    def names(self) -> list[str]:
        return [flag.name.lower() for flag in HardwareError if flag & self]


class OperatingMode(IntEnum):
    CURRENT = 0
    VELOCITY = 1
    POSITION = 3
    EXTENDED_POSITION = 4
    CURRENT_BASED_POSITION = 5
    PWM = 16


BAUD_RATES = {0: 9600, 1: 57600, 2: 115200, 3: 1_000_000, 4: 2_000_000, 5: 3_000_000, 6: 4_000_000, 7: 4_500_000}


def baud_code(baud: int) -> int:
    """The Baud Rate register value for ``baud`` bit/s, or ValueError naming the valid rates."""
    for code, rate in BAUD_RATES.items():
        if rate == baud:
            return code
    raise ValueError(f"{baud} bit/s is not an XM430 baud rate; valid: {sorted(BAUD_RATES.values())}")


@dataclass(frozen=True)
class Field:
    name: str
    address: int
    size: int
    writable: bool
    default: int = 0
    minimum: int = 0
    maximum: int = 0
    signed: bool = False

    @property
    def eeprom(self) -> bool:
        return self.address < EEPROM_END


def _f(name, address, size, writable, default=0, minimum=0, maximum=None, signed=False) -> Field:
    if maximum is None:
        maximum = (1 << (8 * size)) - 1 if not signed else (1 << (8 * size - 1)) - 1
    return Field(name, address, size, writable, default, minimum, maximum, signed)


FIELDS: tuple[Field, ...] = (
    _f("model_number", 0, 2, False, MODEL_NUMBER),
    _f("model_information", 2, 4, False, 0),
    _f("firmware_version", 6, 1, False, FIRMWARE_VERSION),
    _f("id", 7, 1, True, 1, 0, 252),
    _f("baud_rate", 8, 1, True, 1, 0, 7),
    _f("return_delay_time", 9, 1, True, 250, 0, 254),
    _f("drive_mode", 10, 1, True, 0, 0, 13),
    _f("operating_mode", 11, 1, True, 3, 0, 16),
    _f("secondary_id", 12, 1, True, 255, 0, 255),
    _f("protocol_type", 13, 1, True, 2, 1, 2),
    _f("homing_offset", 20, 4, True, 0, -1_044_479, 1_044_479, signed=True),
    _f("moving_threshold", 24, 4, True, 10, 0, 1023),
    _f("temperature_limit", 31, 1, True, 80, 0, 100),
    _f("max_voltage_limit", 32, 2, True, 160, 95, 160),
    _f("min_voltage_limit", 34, 2, True, 95, 95, 160),
    _f("pwm_limit", 36, 2, True, 885, 0, 885),
    _f("current_limit", 38, 2, True, 1193, 0, 1193),
    _f("velocity_limit", 44, 4, True, 200, 0, 1023),
    _f("max_position_limit", 48, 4, True, 4095, 0, 4095),
    _f("min_position_limit", 52, 4, True, 0, 0, 4095),
    _f("startup_configuration", 60, 1, True, 0, 0, 3),
    _f("shutdown", 63, 1, True, 0x34, 0, 0x3D),
    _f("torque_enable", 64, 1, True, 0, 0, 1),
    _f("led", 65, 1, True, 0, 0, 1),
    _f("status_return_level", 68, 1, True, 2, 0, 2),
    _f("registered_instruction", 69, 1, False, 0),
    _f("hardware_error_status", 70, 1, False, 0),
    _f("velocity_i_gain", 76, 2, True, 1920, 0, 16383),
    _f("velocity_p_gain", 78, 2, True, 100, 0, 16383),
    _f("position_d_gain", 80, 2, True, 0, 0, 16383),
    _f("position_i_gain", 82, 2, True, 0, 0, 16383),
    _f("position_p_gain", 84, 2, True, 800, 0, 16383),
    _f("feedforward_2nd_gain", 88, 2, True, 0, 0, 16383),
    _f("feedforward_1st_gain", 90, 2, True, 0, 0, 16383),
    _f("bus_watchdog", 98, 1, True, 0, -1, 127, signed=True),
    _f("goal_pwm", 100, 2, True, 0, -885, 885, signed=True),
    _f("goal_current", 102, 2, True, 0, -1193, 1193, signed=True),
    _f("goal_velocity", 104, 4, True, 0, -1023, 1023, signed=True),
    _f("profile_acceleration", 108, 4, True, 0, 0, 32767),
    _f("profile_velocity", 112, 4, True, 0, 0, 32767),
    _f("goal_position", 116, 4, True, 0, 0, 4095, signed=True),
    _f("realtime_tick", 120, 2, False, 0),
    _f("moving", 122, 1, False, 0),
    _f("moving_status", 123, 1, False, 0),
    _f("present_pwm", 124, 2, False, 0, signed=True),
    _f("present_current", 126, 2, False, 0, signed=True),
    _f("present_velocity", 128, 4, False, 0, signed=True),
    _f("present_position", 132, 4, False, 0, signed=True),
    _f("velocity_trajectory", 136, 4, False, 0, signed=True),
    _f("position_trajectory", 140, 4, False, 0, signed=True),
    _f("present_input_voltage", 144, 2, False, 120),
    _f("present_temperature", 146, 1, False, 30),
    _f("backup_ready", 147, 1, False, 0),
)

BY_NAME: dict[str, Field] = {f.name: f for f in FIELDS}


def field(name: str) -> Field:
    return BY_NAME[name]


# The block the driver reads every cycle: moving .. present position, contiguous.
STATE_START = BY_NAME["moving"].address
STATE_LENGTH = BY_NAME["present_position"].address + 4 - STATE_START


def to_signed(value: int, size: int) -> int:
    bits = 8 * size
    value &= (1 << bits) - 1
    return value - (1 << bits) if value >= 1 << (bits - 1) else value


def to_unsigned(value: int, size: int) -> int:
    return value & ((1 << (8 * size)) - 1)


def pack(value: int, size: int) -> bytes:
    return to_unsigned(value, size).to_bytes(size, "little")


def unpack(data: bytes | bytearray | list[int], offset: int, size: int, signed: bool = False) -> int:
    value = int.from_bytes(bytes(data[offset:offset + size]), "little")
    return to_signed(value, size) if signed else value
