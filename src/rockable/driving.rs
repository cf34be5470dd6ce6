//! Rockable driving systems (`drivingSystem.txt`): `Control MODE BODY VALUE` records. The velocity
//! modes `_x_Vel_`, `_y_Vel_` and `_z_Vel_` are read; any other mode or keyword is an error naming the
//! line, since a driving this program cannot reproduce must not be dropped silently.

use super::RockableError;
use super::tokens::Tokens;
use std::path::Path;

/// One imposed velocity component.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Control {
    /// Driven body (index among the particles).
    pub body: usize,
    /// Axis: 0 x, 1 y, 2 z.
    pub axis: usize,
    /// Imposed velocity, m/s.
    pub velocity: f64,
    /// Line in the file.
    pub line: usize,
}

/// Reads a driving system.
pub fn read_driving(path: &Path) -> Result<(Vec<Control>, Tokens), RockableError> {
    let mut t = Tokens::read(path)?;
    let mut out = Vec::new();
    while let Some(key) = t.next_token() {
        if key.text != "Control" {
            return Err(t.error_at(
                key.line,
                format!(
                    "unknown keyword '{}': only 'Control MODE BODY VALUE' is read",
                    key.text
                ),
            ));
        }
        let mode = t.expect("a control mode")?;
        let body = t.count("the driven body")?;
        let velocity = t.number("the imposed value")?;
        let axis = match mode.text.as_str() {
            "_x_Vel_" => 0,
            "_y_Vel_" => 1,
            "_z_Vel_" => 2,
            other => {
                return Err(t.error_at(
                    mode.line,
                    format!(
                        "control mode '{other}' is not read: only _x_Vel_, _y_Vel_ and _z_Vel_"
                    ),
                ));
            }
        };
        out.push(Control {
            body,
            axis,
            velocity,
            line: key.line,
        });
    }
    Ok((out, t))
}
