//! A throwaway PostgreSQL cluster for tests: `initdb` into a temporary
//! directory, a free loopback port, the unix socket in that directory,
//! trust authentication, fsync off. Run as the `postgres` user when the
//! tests run as root (PostgreSQL refuses to run as root). Debian keeps
//! `initdb` and `pg_ctl` off the PATH: `pg_config --bindir` says where
//! (or `/usr/lib/postgresql/N/bin`).
//!
//! One cluster per test binary, started on first use; a watchdog shell
//! stops it and removes its directory once the test process is gone (a
//! static is never dropped). Each caller gets its own database.
//!
//! Without PostgreSQL the tests that need it print a line and pass,
//! unless `FILAMENT_REQUIRE_PG` is set (CI sets it), when they panic.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

pub struct Cluster {
    bindir: PathBuf,
    dir: PathBuf,
    pub port: u16,
    as_postgres: bool,
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

/// Where `initdb` is: `pg_config --bindir`, or else the newest
/// `/usr/lib/postgresql/N/bin` (Debian's server package alone does not put
/// pg_config on the PATH).
fn bindir() -> Option<PathBuf> {
    let from_pg_config = Command::new("pg_config")
        .arg("--bindir")
        .output()
        .ok()
        .map(|o| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()));
    let mut debian: Vec<PathBuf> = std::fs::read_dir("/usr/lib/postgresql")
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.path().join("bin"))
                .collect()
        })
        .unwrap_or_default();
    debian.sort_by_key(|p| {
        p.parent()
            .and_then(|v| v.file_name())
            .and_then(|v| v.to_str())
            .and_then(|v| v.parse::<u32>().ok())
            .unwrap_or(0)
    });
    from_pg_config
        .into_iter()
        .chain(debian.into_iter().rev())
        .find(|d| d.join("initdb").exists())
}

/// Makes `path` (and, `recursive`, all below it) the `postgres` user's,
/// for a server run as that user.
fn give_to_postgres(path: &Path, recursive: bool) {
    let st = Command::new("chown")
        .args(recursive.then_some("-R"))
        .arg("postgres:postgres")
        .arg(path)
        .status()
        .unwrap_or_else(|e| panic!("chown: {e}"));
    assert!(st.success(), "chown postgres {}", path.display());
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .unwrap_or_else(|e| panic!("a free port: {e}"))
}

impl Cluster {
    fn command(&self, tool: &str) -> Command {
        let path = self.bindir.join(tool);
        if self.as_postgres {
            let mut c = Command::new("runuser");
            c.args(["-u", "postgres", "--"]).arg(path);
            c
        } else {
            Command::new(path)
        }
    }

    #[track_caller]
    fn run(&self, tool: &str, args: &[&str]) {
        let out = self
            .command(tool)
            .args(args)
            .stdin(Stdio::null())
            .output()
            .unwrap_or_else(|e| panic!("run {tool}: {e}"));
        assert!(
            out.status.success(),
            "{tool} {args:?}: measured {}, expected success (stderr {})",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    }

    fn start_new() -> Cluster {
        let c = Cluster::init();
        c.start();
        c.watchdog();
        c
    }

    /// initdb into a new directory; not started.
    fn init() -> Cluster {
        let bindir = bindir().unwrap_or_else(|| panic!("no PostgreSQL (pg_config --bindir)"));
        let as_postgres = is_root();
        static CLUSTERS: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "filament-pg-{}-{}",
            std::process::id(),
            CLUSTERS.fetch_add(1, Ordering::SeqCst)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("mkdir {}: {e}", dir.display()));
        if as_postgres {
            give_to_postgres(&dir, false);
        }
        let c = Cluster {
            bindir,
            dir,
            port: free_port(),
            as_postgres,
        };
        let data = c.data();
        c.run(
            "initdb",
            &[
                "-D",
                &data,
                "-A",
                "trust",
                "-U",
                "postgres",
                "--no-sync",
                "-E",
                "UTF8",
            ],
        );
        c
    }

    fn data(&self) -> String {
        self.dir.join("data").display().to_string()
    }

    /// Starts the server (again) and waits until it accepts connections.
    pub fn start(&self) {
        let mut opts = format!(
            "-p {} -c listen_addresses=127.0.0.1 -c unix_socket_directories={} -c fsync=off \
             -c max_connections=200",
            self.port,
            self.dir.display()
        );
        if self.dir.join("server.crt").exists() {
            opts.push_str(&format!(
                " -c ssl=on -c ssl_cert_file={0}/server.crt -c ssl_key_file={0}/server.key",
                self.dir.display()
            ));
        }
        let log = self.dir.join("log");
        let out = self
            .command("pg_ctl")
            .args(["-D", &self.data(), "-o", &opts, "-l"])
            .arg(&log)
            .args(["-w", "start"])
            .stdin(Stdio::null())
            .output()
            .unwrap_or_else(|e| panic!("run pg_ctl: {e}"));
        assert!(
            out.status.success(),
            "pg_ctl start {opts} in {}: measured {} (stderr {}), expected success (server log: {})",
            self.dir.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr),
            std::fs::read_to_string(&log).unwrap_or_default()
        );
    }

    /// Fast shutdown: clients are disconnected, the server stops.
    pub fn stop_fast(&self) {
        self.run("pg_ctl", &["-D", &self.data(), "-m", "fast", "-w", "stop"]);
    }

    /// Stops the cluster and removes its directory once this process ends.
    fn watchdog(&self) {
        let stop = format!(
            "{}{} -D {} -m immediate stop",
            if self.as_postgres {
                "runuser -u postgres -- "
            } else {
                ""
            },
            self.bindir.join("pg_ctl").display(),
            self.data()
        );
        let script = format!(
            "while kill -0 {pid} 2>/dev/null; do sleep 1; done; {stop} >/dev/null 2>&1; rm -rf {dir}",
            pid = std::process::id(),
            dir = self.dir.display()
        );
        let _ = Command::new("sh")
            .args(["-c", &script])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn();
    }

    /// A new empty database's URL.
    pub fn new_database(&self, tag: &str) -> String {
        static N: AtomicUsize = AtomicUsize::new(0);
        let name = format!(
            "t_{}_{}",
            tag.replace(|c: char| !c.is_ascii_alphanumeric(), "_"),
            N.fetch_add(1, Ordering::SeqCst)
        );
        self.database(&name)
    }

    /// The URL of database `name`, created if it does not exist.
    pub fn database(&self, name: &str) -> String {
        let port = self.port.to_string();
        let out = self
            .command("psql")
            .args(["-h", "127.0.0.1", "-p", &port, "-U", "postgres", "-tAc"])
            .arg(format!(
                "SELECT 1 FROM pg_database WHERE datname = '{name}'"
            ))
            .output()
            .unwrap_or_else(|e| panic!("psql: {e}"));
        if String::from_utf8_lossy(&out.stdout).trim() != "1" {
            self.run(
                "psql",
                &[
                    "-h",
                    "127.0.0.1",
                    "-p",
                    &port,
                    "-U",
                    "postgres",
                    "-qc",
                    &format!("CREATE DATABASE {name}"),
                ],
            );
        }
        format!("postgres://postgres@127.0.0.1:{}/{name}", self.port)
    }
}

/// The shared cluster of this test binary, or None (with a printed line)
/// when PostgreSQL is not installed and `FILAMENT_REQUIRE_PG` is unset.
pub fn cluster(test: &str) -> Option<&'static Cluster> {
    static CLUSTER: OnceLock<Option<Cluster>> = OnceLock::new();
    let c = CLUSTER.get_or_init(|| bindir().map(|_| Cluster::start_new()));
    if c.is_none() {
        if std::env::var_os("FILAMENT_REQUIRE_PG").is_some() {
            panic!("{test}: FILAMENT_REQUIRE_PG is set but PostgreSQL is not installed (pg_config --bindir)");
        }
        println!("{test}: skipped: PostgreSQL is not installed (pg_config --bindir)");
    }
    c.as_ref()
}

/// A cluster of its own, for a test that stops and starts it.
pub fn own_cluster(test: &str) -> Option<Cluster> {
    cluster(test)?;
    Some(Cluster::start_new())
}

/// A cluster of its own that takes TCP connections over TLS only, with a
/// server certificate for 127.0.0.1 signed by a test CA; the CA's PEM file.
pub fn own_tls_cluster(test: &str) -> Option<(Cluster, PathBuf)> {
    cluster(test)?;
    let c = Cluster::init();
    let d = c.dir.display().to_string();
    let script = format!(
        "set -e; cd {d}
         openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes \
           -keyout ca.key -out ca.crt -days 2 -subj /CN=filament-test-ca \
           -addext basicConstraints=critical,CA:TRUE -addext keyUsage=critical,keyCertSign
         openssl req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes \
           -keyout server.key -out server.csr -subj /CN=127.0.0.1
         printf 'subjectAltName=IP:127.0.0.1\nbasicConstraints=CA:FALSE\nextendedKeyUsage=serverAuth\n' > ext
         openssl x509 -req -in server.csr -CA ca.crt -CAkey ca.key -CAcreateserial \
           -out server.crt -days 2 -extfile ext
         chmod 600 server.key
         printf 'local all all trust\nhostssl all all 127.0.0.1/32 trust\n' > data/pg_hba.conf"
    );
    let out = Command::new("sh")
        .args(["-c", &script])
        .output()
        .unwrap_or_else(|e| panic!("sh: {e}"));
    assert!(
        out.status.success(),
        "test certificates: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    if c.as_postgres {
        give_to_postgres(&c.dir, true);
    }
    c.start();
    c.watchdog();
    let ca = c.dir.join("ca.crt");
    Some((c, ca))
}

/// A cluster of its own whose TCP connections need a password
/// (scram-sha-256); its Unix socket (in its directory) trusts the
/// `postgres` user, the database's administrator ([`Cluster::admin`]).
pub fn own_password_cluster(test: &str) -> Option<Cluster> {
    cluster(test)?;
    let c = Cluster::init();
    let hba = c.dir.join("data").join("pg_hba.conf");
    std::fs::write(
        &hba,
        "local all all trust\nhost all all 127.0.0.1/32 scram-sha-256\n",
    )
    .unwrap_or_else(|e| panic!("write {}: {e}", hba.display()));
    if c.as_postgres {
        give_to_postgres(&hba, false);
    }
    c.start();
    c.watchdog();
    Some(c)
}

impl Cluster {
    /// Runs a client tool (`createuser`, `createdb`, `psql`) as the
    /// database's administrator over the Unix socket, with `input` on its
    /// stdin, as an administrator would on the database host.
    pub fn admin(&self, tool: &str, args: &[&str], input: &str) -> std::process::Output {
        use std::io::Write;
        let mut child = self
            .command(tool)
            .env("PGHOST", &self.dir)
            .env("PGPORT", self.port.to_string())
            .env("PGUSER", "postgres")
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("run {tool}: {e}"));
        if let Some(mut stdin) = child.stdin.take() {
            let _ = stdin.write_all(input.as_bytes());
        }
        child
            .wait_with_output()
            .unwrap_or_else(|e| panic!("wait for {tool}: {e}"))
    }
}

/// The data directory as a database name, for tests that restart a
/// server on "the same data" (its database).
pub fn database_for(dir: &Path) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in dir.display().to_string().bytes() {
        h = (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3);
    }
    format!("d_{h:016x}")
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = self
            .command("pg_ctl")
            .args(["-D", &self.data(), "-m", "immediate", "stop"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}
