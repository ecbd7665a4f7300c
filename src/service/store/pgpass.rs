//! The PostgreSQL password a store URL leaves out, found where libpq finds
//! it (tokio-postgres reads neither): the `PGPASSWORD` environment
//! variable, else the password file (`PGPASSFILE`, or `~/.pgpass`).
//!
//! The file has libpq's format: one `host:port:database:user:password` per
//! line, `*` in any of the first four fields for any value, `\:` and `\\`
//! for a colon and a backslash, `#` starting a comment; the first line that
//! matches the connection gives the password. A Unix-socket connection
//! matches the host `localhost`. As libpq does, a file that its group or
//! others may read is ignored, with a warning.

use std::path::PathBuf;
use tokio_postgres::config::Host;
use tokio_postgres::Config;

/// PostgreSQL's port when a URL gives none.
const DEFAULT_PORT: u16 = 5432;

/// What a password file's line is matched against: the connection's first
/// host and its port, the database and the user.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Target {
    pub host: String,
    pub port: u16,
    pub database: String,
    pub user: String,
}

impl Target {
    /// The target of a connection configuration; None without a user.
    pub fn of(config: &Config) -> Option<Target> {
        let user = config.get_user()?.to_string();
        let host = match config.get_hosts().first() {
            Some(Host::Tcp(h)) => h.clone(),
            Some(Host::Unix(_)) | None => "localhost".to_string(),
        };
        Some(Target {
            host,
            port: config.get_ports().first().copied().unwrap_or(DEFAULT_PORT),
            database: config.get_dbname().unwrap_or(&user).to_string(),
            user,
        })
    }

    fn fields(&self) -> [String; 4] {
        [
            self.host.clone(),
            self.port.to_string(),
            self.database.clone(),
            self.user.clone(),
        ]
    }
}

/// A line's fields, `\` escapes undone: the first four split at unescaped
/// colons, the password the rest of the line.
fn fields(line: &str) -> Option<[String; 5]> {
    let mut out: Vec<String> = vec![String::new()];
    let mut chars = line.chars();
    while let Some(c) = chars.next() {
        let last = out.len() - 1;
        match c {
            '\\' => out[last].extend(chars.next()),
            ':' if out.len() < 5 => out.push(String::new()),
            c => out[last].push(c),
        }
    }
    out.try_into().ok()
}

/// The password of the first line of a password file's `text` that
/// matches `target`.
pub fn lookup(text: &str, target: &Target) -> Option<String> {
    let wanted = target.fields();
    text.lines()
        .filter(|l| !l.trim_start().starts_with('#'))
        .filter_map(fields)
        .find(|f| f[..4].iter().zip(&wanted).all(|(f, w)| f == "*" || f == w))
        .map(|[.., password]| password)
}

/// The password file libpq would read: `PGPASSFILE`, else `~/.pgpass`.
fn password_file() -> Option<PathBuf> {
    std::env::var_os("PGPASSFILE")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".pgpass")))
}

/// The password file's text, unless it is missing or others may read it.
fn read_private(path: &PathBuf) -> Option<String> {
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(path).ok()?.permissions().mode();
    if mode & 0o077 != 0 {
        tracing::warn!(
            file = %path.display(),
            "password file ignored: its group or others may read it (chmod 600 it)"
        );
        return None;
    }
    std::fs::read_to_string(path).ok()
}

/// Gives `config` the password its URL left out: `PGPASSWORD`, else the
/// password file's line for its target. A URL's own password is kept.
pub fn fill(config: &mut Config) {
    if config.get_password().is_some() {
        return;
    }
    let password = std::env::var("PGPASSWORD")
        .ok()
        .filter(|p| !p.is_empty())
        .or_else(|| {
            let target = Target::of(config)?;
            lookup(&read_private(&password_file()?)?, &target)
        });
    if let Some(p) = password {
        config.password(p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::str::FromStr;

    fn target(url: &str) -> Target {
        Target::of(&Config::from_str(url).expect("url")).expect("a user")
    }

    #[test]
    fn a_url_gives_the_target_with_libpq_defaults() {
        assert_eq!(
            target("postgres://filament@db.lab:6543/runs"),
            Target {
                host: "db.lab".into(),
                port: 6543,
                database: "runs".into(),
                user: "filament".into()
            }
        );
        let t = target("postgres://filament@db.lab");
        assert_eq!((t.port, t.database.as_str()), (5432, "filament"));
        assert_eq!(target("postgres://u@%2Ftmp/d").host, "localhost");
        assert_eq!(
            Target::of(&Config::from_str("postgres://db.lab/d").expect("url")),
            None
        );
    }

    #[test]
    fn the_first_matching_line_gives_the_password() {
        let t = target("postgres://filament@db.lab:5432/filament");
        let file = "# host:port:database:user:password\n\
                    other.lab:5432:filament:filament:no\n\
                    db.lab:5432:filament:someone:no\n\
                    db.lab:*:filament:filament:pa\\:ss\\\\word:x\n\
                    *:*:*:*:fallback\n";
        assert_eq!(lookup(file, &t).as_deref(), Some("pa:ss\\word:x"));
        assert_eq!(
            lookup(file, &target("postgres://x@elsewhere/y")).as_deref(),
            Some("fallback")
        );
        assert_eq!(lookup("db.lab:5432:filament\n", &t), None);
        assert_eq!(lookup("", &t), None);
    }
}
