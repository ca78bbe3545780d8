//! Closed choices (kernels, integrators, checks, formats, …) as plain enums
//! with a name for each value, `FromStr` and `Display`, so the library needs no
//! command-line crate: `cli.rs` turns [`Choice::NAMES`] into the values its
//! `--help` lists.

/// An enum whose values have names.
pub trait Choice: Copy + Sized + 'static {
    /// Every value, in declaration order.
    const ALL: &'static [Self];
    /// Their names, in the same order.
    const NAMES: &'static [&'static str];
    /// What to call the choice in an error ("kernel", "check", …).
    const WHAT: &'static str;

    /// This value's name.
    fn name(self) -> &'static str;

    /// The value with this name, or `None`.
    fn from_name(name: &str) -> Option<Self> {
        Self::NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| Self::ALL[i])
    }
}

/// The error of parsing a name that is not one of the choice's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} '{given}': accepted are {accepted}")]
pub struct UnknownChoice {
    /// What the choice is.
    pub what: &'static str,
    /// The name given.
    pub given: String,
    /// The accepted names, comma-separated.
    pub accepted: String,
}

/// Declares a closed choice: the enum, [`Choice`], `Display` and `FromStr`.
#[macro_export]
#[doc(hidden)]
macro_rules! choice {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident : $what:literal {
            $( $(#[$vmeta:meta])* $variant:ident => $text:literal ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        $vis enum $name {
            $( $(#[$vmeta])* $variant ),+
        }

        impl $crate::choice::Choice for $name {
            const ALL: &'static [Self] = &[$($name::$variant),+];
            const NAMES: &'static [&'static str] = &[$($text),+];
            const WHAT: &'static str = $what;
            fn name(self) -> &'static str {
                $name::name(self)
            }
        }

        impl $name {
            /// Its name, as the command line spells it.
            $vis fn name(self) -> &'static str {
                match self { $($name::$variant => $text),+ }
            }
        }

        impl ::std::fmt::Display for $name {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str($crate::choice::Choice::name(*self))
            }
        }

        impl ::std::str::FromStr for $name {
            type Err = $crate::choice::UnknownChoice;
            fn from_str(s: &str) -> ::std::result::Result<Self, Self::Err> {
                <Self as $crate::choice::Choice>::from_name(s).ok_or_else(|| {
                    $crate::choice::UnknownChoice {
                        what: <Self as $crate::choice::Choice>::WHAT,
                        given: s.to_string(),
                        accepted: <Self as $crate::choice::Choice>::NAMES.join(", "),
                    }
                })
            }
        }
    };
}
