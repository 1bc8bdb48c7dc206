//! Per-face files (labels, weights): one grammar for every file that holds one value per face,
//! and the mapping of such values from the faces of the input to those of the repaired mesh.
//!
//! Grammar: values separated by whitespace or commas, in face order; `#` starts a comment that
//! runs to the end of the line; blank lines are ignored. Labels are integers in `0..2³²`,
//! weights finite numbers `≥ 0`.

use thiserror::Error;

/// Why a per-face file cannot be read.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PerFaceError {
    /// A token is not a value of the file's kind.
    #[error("line {line}: not {expected}: {token:?}")]
    BadToken {
        /// 1-based line number.
        line: usize,
        /// The token (at most 40 characters).
        token: String,
        /// What was expected ("a label", "a number").
        expected: &'static str,
    },
    /// A weight is negative or not finite.
    #[error("line {line}: weight {value} is invalid: weights must be finite and >= 0")]
    InvalidWeight {
        /// 1-based line number.
        line: usize,
        /// The value.
        value: f64,
    },
    /// The file does not hold one value per face.
    #[error("{got} values for {expected} faces (one per face, in input order)")]
    Count {
        /// Number of faces.
        expected: usize,
        /// Number of values read.
        got: usize,
    },
}

/// The tokens of `text` with their 1-based line numbers.
fn tokens(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines().enumerate().flat_map(|(i, line)| {
        let content = line.split('#').next().unwrap_or("");
        content
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty())
            .map(move |t| (i + 1, t))
    })
}

/// Parses a labels file (see the module documentation).
///
/// # Errors
/// [`PerFaceError::BadToken`] at the first token that is not an integer in `0..2³²`.
pub fn parse_labels(text: &str) -> Result<Vec<u32>, PerFaceError> {
    tokens(text)
        .map(|(line, t)| {
            t.parse::<u32>().map_err(|_| PerFaceError::BadToken {
                line,
                token: t.chars().take(40).collect(),
                expected: "a label",
            })
        })
        .collect()
}

/// Parses a weights file (see the module documentation).
///
/// # Errors
/// [`PerFaceError::BadToken`] at the first token that is not a number,
/// [`PerFaceError::InvalidWeight`] at the first negative or non-finite one.
pub fn parse_weights(text: &str) -> Result<Vec<f64>, PerFaceError> {
    tokens(text)
        .map(|(line, t)| {
            let value: f64 = t.parse().map_err(|_| PerFaceError::BadToken {
                line,
                token: t.chars().take(40).collect(),
                expected: "a number",
            })?;
            if value.is_finite() && value >= 0.0 {
                Ok(value)
            } else {
                Err(PerFaceError::InvalidWeight { line, value })
            }
        })
        .collect()
}

/// Values given per input face, carried to the faces of the repaired mesh: `face_map[f]` is the
/// input face of repaired face `f` (see [`crate::mesh::repair::Repaired::face_map`]).
///
/// # Errors
/// [`PerFaceError::Count`] when `values` does not have `input_faces` entries.
pub fn to_repaired_faces<T: Copy>(
    values: &[T],
    input_faces: usize,
    face_map: &[u32],
) -> Result<Vec<T>, PerFaceError> {
    if values.len() != input_faces {
        return Err(PerFaceError::Count {
            expected: input_faces,
            got: values.len(),
        });
    }
    Ok(face_map.iter().map(|&f| values[f as usize]).collect())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn one_grammar_for_labels_and_weights() {
        let text = "0 1,2\n# comment\n3 # four\n\n 4\t5";
        assert_eq!(parse_labels(text).unwrap(), vec![0, 1, 2, 3, 4, 5]);
        assert_eq!(
            parse_weights(text).unwrap(),
            vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
        );
        assert_eq!(parse_weights("0.5\n2e-3 # x\n").unwrap(), vec![0.5, 0.002]);
        assert!(matches!(
            parse_labels("0\n-1"),
            Err(PerFaceError::BadToken { line: 2, .. })
        ));
        assert!(matches!(
            parse_weights("1\nabc"),
            Err(PerFaceError::BadToken { line: 2, .. })
        ));
        assert!(matches!(
            parse_weights("1\n\n-2"),
            Err(PerFaceError::InvalidWeight { line: 3, .. })
        ));
        assert!(matches!(
            parse_weights("nan"),
            Err(PerFaceError::InvalidWeight { line: 1, .. })
        ));
    }

    #[test]
    fn values_follow_the_repaired_faces() {
        // input faces 0..4; the repair dropped face 1 and kept 0, 2, 3
        assert_eq!(
            to_repaired_faces(&[10, 11, 12, 13], 4, &[0, 2, 3]).unwrap(),
            vec![10, 12, 13]
        );
        assert_eq!(
            to_repaired_faces(&[1.0], 4, &[0, 2, 3]),
            Err(PerFaceError::Count {
                expected: 4,
                got: 1
            })
        );
    }
}
