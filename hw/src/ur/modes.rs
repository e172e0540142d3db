//! The controller's robot mode, safety mode and program runtime state, as RTDE reports them.

use std::fmt;

macro_rules! controller_enum {
    ($(#[$m:meta])* $name:ident : $repr:ty { $($(#[$vm:meta])* $var:ident = $val:expr, $text:literal;)* }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum $name {
            $($(#[$vm])* $var,)*
            /// A value this driver does not know (newer controller software).
            Unknown($repr),
        }

        impl $name {
            /// From the controller's number.
            pub fn from_code(code: $repr) -> Self {
                match code {
                    $($val => Self::$var,)*
                    other => Self::Unknown(other),
                }
            }

            /// The controller's number.
            pub fn code(self) -> $repr {
                match self {
                    $(Self::$var => $val,)*
                    Self::Unknown(c) => c,
                }
            }

            /// The controller's name (as the dashboard server spells it).
            pub fn text(self) -> String {
                match self {
                    $(Self::$var => $text.to_owned(),)*
                    Self::Unknown(c) => format!("UNKNOWN({c})"),
                }
            }

            /// Parse the dashboard server's name.
            pub fn from_text(text: &str) -> Option<Self> {
                match text.trim() {
                    $($text => Some(Self::$var),)*
                    _ => None,
                }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(&self.text())
            }
        }
    };
}

controller_enum! {
    /// `robot_mode`.
    RobotMode: i32 {
        /// No controller.
        NoController = -1, "NO_CONTROLLER";
        /// Disconnected.
        Disconnected = 0, "DISCONNECTED";
        /// Safety configuration to confirm.
        ConfirmSafety = 1, "CONFIRM_SAFETY";
        /// Booting.
        Booting = 2, "BOOTING";
        /// Power off.
        PowerOff = 3, "POWER_OFF";
        /// Powered, brakes engaged.
        PowerOn = 4, "POWER_ON";
        /// Idle (brakes releasing or released, no program).
        Idle = 5, "IDLE";
        /// Backdrive.
        Backdrive = 6, "BACKDRIVE";
        /// Running: brakes released, ready to move.
        Running = 7, "RUNNING";
        /// Updating firmware.
        UpdatingFirmware = 8, "UPDATING_FIRMWARE";
    }
}

controller_enum! {
    /// `safety_mode`.
    SafetyMode: i32 {
        /// Normal.
        Normal = 1, "NORMAL";
        /// Reduced mode (slower, still moving).
        Reduced = 2, "REDUCED";
        /// Protective stop.
        ProtectiveStop = 3, "PROTECTIVE_STOP";
        /// Recovery.
        Recovery = 4, "RECOVERY";
        /// Safeguard stop.
        SafeguardStop = 5, "SAFEGUARD_STOP";
        /// System emergency stop.
        SystemEmergencyStop = 6, "SYSTEM_EMERGENCY_STOP";
        /// Robot emergency stop.
        RobotEmergencyStop = 7, "ROBOT_EMERGENCY_STOP";
        /// Violation.
        Violation = 8, "VIOLATION";
        /// Fault.
        Fault = 9, "FAULT";
        /// Validating joint ids.
        ValidateJointId = 10, "VALIDATE_JOINT_ID";
        /// Undefined.
        Undefined = 11, "UNDEFINED_SAFETY_MODE";
        /// Automatic-mode safeguard stop.
        AutomaticModeSafeguardStop = 12, "AUTOMATIC_MODE_SAFEGUARD_STOP";
        /// Three-position enabling stop.
        ThreePositionEnablingStop = 13, "SYSTEM_THREE_POSITION_ENABLING_STOP";
    }
}

impl SafetyMode {
    /// The arm may move (normal or reduced).
    pub fn allows_motion(self) -> bool {
        matches!(self, Self::Normal | Self::Reduced)
    }
}

controller_enum! {
    /// `runtime_state` of the controller's program.
    RuntimeState: u32 {
        /// Stopping.
        Stopping = 0, "STOPPING";
        /// Stopped.
        Stopped = 1, "STOPPED";
        /// Playing.
        Playing = 2, "PLAYING";
        /// Pausing.
        Pausing = 3, "PAUSING";
        /// Paused.
        Paused = 4, "PAUSED";
        /// Resuming.
        Resuming = 5, "RESUMING";
    }
}
