//! The real `tornado-guard serve` binary in a child process, logging JSON
//! lines that the test reads.

use serde_json::Value;
use std::time::Duration;

/// The real binary serving a database, in a child process.
pub struct Child {
    pub process: std::process::Child,
    pub base: String,
    pub log: std::sync::mpsc::Receiver<Value>,
}

impl Child {
    /// Start `serve` on `url` with the extra environment `env` and wait
    /// until it listens.
    pub fn start(url: &str, env: &[(&str, &str)]) -> Child {
        use std::io::{BufRead, BufReader};
        let mut process = std::process::Command::new(env!("CARGO_BIN_EXE_tornado-guard"))
            .args(["serve", "--listen", "127.0.0.1:0", "--log-format", "json"])
            .env("DATABASE_URL", url)
            .envs(env.iter().copied())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let stderr = process.stderr.take().unwrap();
        let (tx, log) = std::sync::mpsc::channel::<Value>();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                let _ = tx.send(serde_json::from_str(&line).expect("JSON log lines"));
            }
        });
        let address = loop {
            let line = log
                .recv_timeout(Duration::from_secs(60))
                .expect("the server logs its address");
            if line["message"] == "listening" {
                break line["address"].as_str().unwrap().to_string();
            }
        };
        Child {
            process,
            base: format!("http://{address}"),
            log,
        }
    }

    pub fn alive(&mut self) -> bool {
        self.process.try_wait().unwrap().is_none()
    }

    /// The next ERROR line logged, waiting up to 10 s for it (the log is
    /// written as the request is answered, not before).
    pub fn next_error(&self) -> Option<Value> {
        self.next_where(|line| line["level"] == "ERROR", Duration::from_secs(10))
    }

    /// The next line logged that `wanted` accepts, waiting up to `wait`.
    pub fn next_where(&self, wanted: impl Fn(&Value) -> bool, wait: Duration) -> Option<Value> {
        let deadline = std::time::Instant::now() + wait;
        while let Some(left) = deadline.checked_duration_since(std::time::Instant::now()) {
            match self.log.recv_timeout(left) {
                Ok(line) if wanted(&line) => return Some(line),
                Ok(_) => continue,
                Err(_) => return None,
            }
        }
        None
    }

    /// SIGTERM the process (a graceful shutdown) and wait up to `wait` for
    /// it to exit; its exit status, None if it is still running.
    pub fn terminate(&mut self, wait: Duration) -> Option<std::process::ExitStatus> {
        let pid = self.process.id().to_string();
        let sent = std::process::Command::new("kill")
            .args(["-TERM", &pid])
            .status();
        assert!(sent.unwrap().success(), "kill -TERM {pid}");
        let deadline = std::time::Instant::now() + wait;
        while std::time::Instant::now() < deadline {
            if let Some(status) = self.process.try_wait().unwrap() {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        None
    }

    /// SIGKILL the process (no shutdown of any kind) and reap it.
    pub fn kill(&mut self) {
        self.process.kill().unwrap();
        self.process.wait().unwrap();
    }
}

impl Drop for Child {
    fn drop(&mut self) {
        let _ = self.process.kill();
        let _ = self.process.wait();
    }
}
