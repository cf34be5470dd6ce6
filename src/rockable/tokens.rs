//! Whitespace tokens with their line numbers: the native files are token streams (a keyword, then its
//! values, wherever the line breaks fall), but errors must name the line.

use super::RockableError;
use std::path::{Path, PathBuf};

/// One token and the 1-based line it sits on.
#[derive(Clone, Debug)]
pub struct Token {
    /// The text.
    pub text: String,
    /// Line number, 1-based.
    pub line: usize,
}

/// A cursor over the tokens of one file.
pub struct Tokens {
    path: PathBuf,
    tokens: Vec<Token>,
    comments: Vec<Token>,
    next: usize,
    last_line: usize,
}

impl Tokens {
    /// Splits `text` (the content of `path`) into tokens. Comments (from `#` to the end of the line, and
    /// lines starting with `/` or `!`) are kept apart (see [`Tokens::comments`]).
    pub fn new(path: &Path, text: &str) -> Self {
        let mut tokens = Vec::new();
        let mut comments = Vec::new();
        let mut last_line = 1;
        for (i, line) in text.lines().enumerate() {
            last_line = i + 1;
            // `#` starts a comment anywhere; the native code also skips lines starting with `/` or `!`.
            let trimmed = line.trim_start();
            let (body, comment) = match line.find('#') {
                _ if trimmed.starts_with('/') || trimmed.starts_with('!') => ("", Some(trimmed)),
                Some(k) => (&line[..k], Some(&line[k..])),
                None => (line, None),
            };
            for t in body.split_whitespace() {
                tokens.push(Token {
                    text: t.to_string(),
                    line: i + 1,
                });
            }
            if let Some(c) = comment {
                comments.push(Token {
                    text: c.trim_end().to_string(),
                    line: i + 1,
                });
            }
        }
        Self {
            path: path.to_path_buf(),
            tokens,
            comments,
            next: 0,
            last_line,
        }
    }

    /// Reads `path` and splits it.
    pub fn read(path: &Path) -> Result<Self, RockableError> {
        let text = crate::io::read_input_text(path).map_err(|e| RockableError {
            path: path.to_path_buf(),
            line: None,
            message: format!("cannot read: {e}"),
        })?;
        Ok(Self::new(path, &text))
    }

    /// How many tokens are left to read.
    pub fn remaining(&self) -> usize {
        self.tokens.len() - self.next
    }

    /// The comments, each from its `#` to the end of its line.
    pub fn comments(&self) -> &[Token] {
        &self.comments
    }

    /// The file the tokens come from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// An error at `line` of this file.
    pub fn error_at(&self, line: usize, message: impl Into<String>) -> RockableError {
        RockableError {
            path: self.path.clone(),
            line: Some(line),
            message: message.into(),
        }
    }

    /// Line of the next token, or of the end of the file.
    pub fn line(&self) -> usize {
        self.tokens
            .get(self.next)
            .map_or(self.last_line, |t| t.line)
    }

    /// The next token without taking it.
    pub fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.next)
    }

    /// Takes the next token, if any.
    pub fn next_token(&mut self) -> Option<Token> {
        let t = self.tokens.get(self.next).cloned();
        if t.is_some() {
            self.next += 1;
        }
        t
    }

    /// Takes the next token; `what` names the expected value in the error at the end of the file.
    pub fn expect(&mut self, what: &str) -> Result<Token, RockableError> {
        self.next_token().ok_or_else(|| {
            self.error_at(
                self.last_line,
                format!("the file ends where {what} was expected (truncated?)"),
            )
        })
    }

    /// Takes the next token and every following token on its line.
    pub fn line_tokens(&mut self) -> Vec<Token> {
        let Some(first) = self.next_token() else {
            return Vec::new();
        };
        let mut out = vec![first];
        while let Some(t) = self.peek() {
            if t.line != out[0].line {
                break;
            }
            out.push(self.next_token().expect("peeked"));
        }
        out
    }

    /// Takes a finite number.
    pub fn number(&mut self, what: &str) -> Result<f64, RockableError> {
        let t = self.expect(what)?;
        self.finite(&t, what)
    }

    /// The finite number `t` holds; `what` names it in the error.
    pub fn finite(&self, t: &Token, what: &str) -> Result<f64, RockableError> {
        match t.text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(self.error_at(
                t.line,
                format!("{what} is '{}': not a finite number", t.text),
            )),
            Err(_) => Err(self.error_at(
                t.line,
                format!("{what} must be a number, found '{}'", t.text),
            )),
        }
    }

    /// Takes a non-negative integer.
    pub fn count(&mut self, what: &str) -> Result<usize, RockableError> {
        let t = self.expect(what)?;
        t.text.parse::<usize>().map_err(|_| {
            self.error_at(
                t.line,
                format!("{what} must be a non-negative integer, found '{}'", t.text),
            )
        })
    }

    /// Takes three finite numbers.
    pub fn vec3(&mut self, what: &str) -> Result<[f64; 3], RockableError> {
        Ok([self.number(what)?, self.number(what)?, self.number(what)?])
    }
}
