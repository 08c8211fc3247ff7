//! Which code made a run: the native solver or a reference code. One type for the
//! run record (`summary.json`'s `code`), the comparator, the decks and the command
//! line (`--codes rust,yade,liggghts`).

use serde::{Deserialize, Serialize};

/// A code that runs a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Code {
    /// The native solver (hydem).
    #[value(alias = "hydem")]
    Rust,
    /// YADE 2023.02a (`yade -n -x deck.py`), through a generated deck.
    Yade,
    /// LIGGGHTS-PUBLIC 3.8.0 (`liggghts -in in.deck`), through a generated deck.
    Liggghts,
}

impl Code {
    /// Lower-case name, as on the command line and in summaries.
    pub fn name(self) -> &'static str {
        match self {
            Code::Rust => "rust",
            Code::Yade => "yade",
            Code::Liggghts => "liggghts",
        }
    }

    /// Parse a name as on the command line (`hydem` is `rust`; case and spaces aside).
    pub fn parse(s: &str) -> Option<Code> {
        match s.trim().to_ascii_lowercase().as_str() {
            "rust" | "hydem" => Some(Code::Rust),
            "yade" => Some(Code::Yade),
            "liggghts" => Some(Code::Liggghts),
            _ => None,
        }
    }

    /// The code itself when it is a reference code (run through a deck).
    pub fn reference(self) -> Option<Code> {
        (self != Code::Rust).then_some(self)
    }
}

impl std::fmt::Display for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
