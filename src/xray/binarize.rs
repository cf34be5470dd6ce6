//! Grey values to solid/void: by a threshold, or for an image that is already binary.

/// Turns grey values into 0/1 voxels.
///
/// With a threshold, a value >= threshold is solid. Without one the image must be binary: 0 is void and
/// a single other value is solid; a second non-zero value means the image is grey and needs a threshold.
/// Checked while streaming, so a large stack is never held as grey values.
#[derive(Clone, Copy, Debug)]
pub struct Binarizer {
    threshold: Option<f64>,
    solid_value: Option<u16>,
}

impl Binarizer {
    /// A binarizer with an optional threshold (grey value, same scale as the image's values).
    pub fn new(threshold: Option<f64>) -> Result<Self, String> {
        if let Some(t) = threshold
            && !t.is_finite()
        {
            return Err(format!("threshold {t} must be a finite grey value"));
        }
        Ok(Self {
            threshold,
            solid_value: None,
        })
    }

    /// Writes the 0/1 voxels of `grey` into `out`; the error names the two non-zero values seen.
    pub fn apply<T: Copy + Into<u16>>(&mut self, grey: &[T], out: &mut [u8]) -> Result<(), String> {
        if let Some(t) = self.threshold {
            for (o, &g) in out.iter_mut().zip(grey) {
                *o = (f64::from(g.into()) >= t) as u8;
            }
            return Ok(());
        }
        for (o, &g) in out.iter_mut().zip(grey) {
            let g: u16 = g.into();
            if g != 0 {
                match self.solid_value {
                    None => self.solid_value = Some(g),
                    Some(s) if s != g => {
                        return Err(format!(
                            "the image is not binary (values {s} and {g} besides 0): give a threshold"
                        ));
                    }
                    Some(_) => {}
                }
            }
            *o = (g != 0) as u8;
        }
        Ok(())
    }
}
