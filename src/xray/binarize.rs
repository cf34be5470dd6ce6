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
    /// A binarizer with an optional threshold (grey value, same scale as the image's values of `bits`
    /// bits), given by `source` (the flag or header field the error names). A threshold outside 1 to
    /// the largest value would make every voxel solid, or none.
    pub fn new(threshold: Option<f64>, bits: u32, source: &str) -> Result<Self, String> {
        let largest = f64::from((1u32 << bits) - 1);
        if let Some(t) = threshold
            && !(t >= 1.0 && t <= largest)
        {
            return Err(format!(
                "{source} {} must be a grey value from 1 to {largest} (the image's {bits}-bit values): outside, every voxel is solid or none is",
                crate::math::shown(t)
            ));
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
