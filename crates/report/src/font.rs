//! Finding a font for plot text. plotters' `ab_glyph` backend has no built-in font, so a
//! TrueType/OpenType file is loaded: the file named by `BIPED_FONT` if set, else the first of
//! [`SYSTEM_FONT_PATHS`] that loads, else DejaVu Sans, which this crate embeds
//! (`fonts/DejaVuSans.ttf`, with its licence beside it) so that plots have text on a machine
//! without any font installed. Only an explicit [`FontChoice::File`] that cannot be loaded
//! leaves a picture without text; it is still drawn, and a [`FontWarning`] says so: the CSV
//! holds the data, the picture is a convenience that must not make a command fail.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Environment variable naming a font file to use before the system paths.
pub const FONT_ENV: &str = "BIPED_FONT";

/// Where common systems keep a plain sans-serif font, tried in this order.
pub const SYSTEM_FONT_PATHS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
    "/usr/share/fonts/truetype/noto/NotoSans-Regular.ttf",
    "/usr/share/fonts/noto/NotoSans-Regular.ttf",
    "/usr/local/share/fonts/DejaVuSans.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "/Library/Fonts/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// The largest font file loaded, bytes (64 MiB; the largest common fonts, CJK ones, are
/// about 30 MB): `BIPED_FONT` naming something larger is not a font.
const MAX_FONT_BYTES: u64 = 64 << 20;

/// DejaVu Sans (Bitstream Vera licence, `fonts/LICENSE-DejaVu.txt`): the font of last resort.
static EMBEDDED_FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Which font a plot or picture should use for its text.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum FontChoice {
    /// `BIPED_FONT`, then [`SYSTEM_FONT_PATHS`], then the embedded DejaVu Sans.
    #[default]
    Auto,
    /// Only this file.
    File(PathBuf),
    /// No text at all, on purpose (no warning is returned).
    Off,
}

/// Returned by plot and picture functions that drew no text because no font could be loaded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FontWarning {
    /// Each file tried, with why it could not be used.
    pub tried: Vec<(PathBuf, String)>,
}

impl fmt::Display for FontWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "no usable font, picture drawn without text (set {FONT_ENV} to a .ttf file); tried:"
        )?;
        for (path, why) in &self.tried {
            write!(f, " {} ({why});", path.display())?;
        }
        Ok(())
    }
}

/// The outcome of looking for a font: the plotters family name to draw text with, or none.
pub(crate) struct Text {
    pub family: Option<&'static str>,
    pub warning: Option<FontWarning>,
}

/// Every font file looked at so far, with the plotters family it was registered as or why it
/// could not be. plotters keeps fonts in a global table that needs `'static` bytes, so each file
/// is read and leaked at most once per process, and a bad file is not leaked again on every plot.
type Loaded = Vec<(PathBuf, Result<&'static str, String>)>;
static LOADED: Mutex<Loaded> = Mutex::new(Vec::new());

pub(crate) fn resolve(choice: &FontChoice) -> Text {
    resolve_from(choice, std::env::var_os(FONT_ENV), SYSTEM_FONT_PATHS)
}

/// `resolve` with the value of `BIPED_FONT` and the system's font paths given.
fn resolve_from(choice: &FontChoice, env: Option<std::ffi::OsString>, system: &[&str]) -> Text {
    if *choice == FontChoice::Off {
        return Text {
            family: None,
            warning: None,
        };
    }
    let mut tried = Vec::new();
    for path in candidates(choice, env, system) {
        match load(&path) {
            Ok(family) => {
                return Text {
                    family: Some(family),
                    warning: None,
                }
            }
            Err(why) => tried.push((path, why)),
        }
    }
    if *choice == FontChoice::Auto {
        match embedded() {
            Ok(family) => {
                return Text {
                    family: Some(family),
                    warning: None,
                }
            }
            Err(why) => tried.push((PathBuf::from("<embedded DejaVuSans.ttf>"), why)),
        }
    }
    Text {
        family: None,
        warning: Some(FontWarning { tried }),
    }
}

/// The files to try for `choice`, given the value of `BIPED_FONT` (an empty value counts as
/// unset).
fn candidates(
    choice: &FontChoice,
    env: Option<std::ffi::OsString>,
    system: &[&str],
) -> Vec<PathBuf> {
    match choice {
        FontChoice::Off => Vec::new(),
        FontChoice::File(p) => vec![p.clone()],
        FontChoice::Auto => env
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
            .into_iter()
            .chain(system.iter().map(PathBuf::from))
            .collect(),
    }
}

/// The embedded font, registered with plotters once per process.
fn embedded() -> Result<&'static str, String> {
    static REGISTERED: std::sync::OnceLock<Result<&'static str, String>> =
        std::sync::OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let family = "biped-font-embedded";
            plotters::style::register_font(
                family,
                plotters::style::FontStyle::Normal,
                EMBEDDED_FONT,
            )
            .map(|()| family)
            .map_err(|_| "the embedded font does not load".to_string())
        })
        .clone()
}

fn load(path: &Path) -> Result<&'static str, String> {
    // A poisoned lock only means another thread panicked while holding it; the list itself is
    // still valid, so keep using it rather than panicking here too.
    let mut loaded = LOADED.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, outcome)) = loaded.iter().find(|(p, _)| p == path) {
        return outcome.clone();
    }
    // Looked at before it is opened: a FIFO would block the read, a device never end it.
    match std::fs::metadata(path) {
        Err(e) => return Err(e.to_string()),
        Ok(m) if !m.is_file() => return Err("not a regular file".to_string()),
        Ok(m) if m.len() > MAX_FONT_BYTES => {
            return Err(format!(
                "{} bytes, over the {} MiB a font file may have",
                m.len(),
                MAX_FONT_BYTES >> 20
            ))
        }
        Ok(_) => {}
    }
    let outcome = match std::fs::read(path) {
        // A missing file is not remembered: it may be installed while a long run goes on, and
        // trying again costs nothing.
        Err(e) => return Err(e.to_string()),
        Ok(bytes) => {
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            let family: &'static str =
                Box::leak(format!("biped-font-{}", loaded.len()).into_boxed_str());
            plotters::style::register_font(family, plotters::style::FontStyle::Normal, bytes)
                .map(|()| family)
                .map_err(|_| "not a TrueType/OpenType font".to_string())
        }
    };
    loaded.push((path.to_path_buf(), outcome.clone()));
    outcome
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_dir;

    #[test]
    fn what_is_not_a_regular_file_is_not_read_as_a_font() {
        let dir = test_dir("font-kinds");
        let e = load(&dir).unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
        #[cfg(unix)]
        {
            assert!(load(Path::new("/dev/zero")).is_err());
            let fifo = dir.join("fifo");
            let made = std::process::Command::new("mkfifo").arg(&fifo).status();
            if made.is_ok_and(|s| s.success()) {
                // On a thread, so that a read that blocks fails the test instead of hanging it.
                let (tx, rx) = std::sync::mpsc::channel();
                std::thread::spawn(move || tx.send(load(&fifo).is_err()));
                let refused = rx.recv_timeout(std::time::Duration::from_secs(10));
                assert_eq!(refused, Ok(true), "a FIFO is refused at once");
            }
        }
    }

    #[test]
    fn off_gives_no_font_and_no_warning() {
        let t = resolve(&FontChoice::Off);
        assert!(t.family.is_none() && t.warning.is_none());
    }

    #[test]
    fn env_var_is_tried_before_system_paths() {
        let with = candidates(
            &FontChoice::Auto,
            Some("/opt/my.ttf".into()),
            SYSTEM_FONT_PATHS,
        );
        assert_eq!(with[0], PathBuf::from("/opt/my.ttf"));
        assert_eq!(with.len(), SYSTEM_FONT_PATHS.len() + 1);
        let empty = candidates(&FontChoice::Auto, Some("".into()), SYSTEM_FONT_PATHS);
        assert_eq!(empty[0], PathBuf::from(SYSTEM_FONT_PATHS[0]));
        let file = candidates(
            &FontChoice::File("a.ttf".into()),
            Some("/opt/my.ttf".into()),
            SYSTEM_FONT_PATHS,
        );
        assert_eq!(file, vec![PathBuf::from("a.ttf")]);
    }

    #[test]
    fn missing_and_invalid_files_give_a_warning_naming_them() {
        let dir = test_dir("font_invalid");
        let junk = dir.join("junk.ttf");
        std::fs::write(&junk, b"this is not a font").unwrap();
        for path in [dir.join("missing.ttf"), junk] {
            let t = resolve(&FontChoice::File(path.clone()));
            assert!(t.family.is_none());
            let w = t.warning.unwrap();
            assert_eq!(w.tried.len(), 1);
            assert_eq!(w.tried[0].0, path);
            assert!(w.to_string().contains(path.to_str().unwrap()));
        }
    }

    #[test]
    fn a_machine_without_any_font_still_gets_text() {
        let dir = test_dir("font_none");
        let missing = dir.join("no-such-font.ttf");
        let t = resolve_from(
            &FontChoice::Auto,
            Some(missing.clone().into_os_string()),
            &["/nonexistent/fonts/DejaVuSans.ttf"],
        );
        assert!(t.warning.is_none(), "{:?}", t.warning);
        assert!(t.family.is_some(), "the embedded font is the last resort");
    }

    #[test]
    fn a_real_font_loads_once() {
        let Some(path) = crate::test_font() else {
            eprintln!("skipped: no system font found");
            return;
        };
        let a = resolve(&FontChoice::File(path.clone())).family.unwrap();
        let b = resolve(&FontChoice::File(path)).family.unwrap();
        assert_eq!(a, b);
    }
}
