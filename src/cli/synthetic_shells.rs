//! `shellcrush synthetic-shells`: synthetic URC results drawn from published statistics, labelled as
//! synthetic.

use crate::calibrate::synthetic::{SyntheticArgs, synthetic_csv};

/// Writes the synthetic results to OUT and says so.
pub fn run(a: SyntheticArgs) -> Result<(), String> {
    let text = synthetic_csv(&a)?;
    crate::io::write_text_atomic(&a.out, &text).map_err(|e| e.to_string())?;
    println!(
        "synthetic-shells: {} shells -> {}",
        a.count,
        a.out.display()
    );
    Ok(())
}
