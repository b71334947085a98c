//! Headless Chromium driven over WebDriver (chromedriver on a free port,
//! fantoccini as the client), with explicit waits on the DOM and
//! screenshots.

use fantoccini::{Client, ClientBuilder, Locator};
use serde_json::{Value, json};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// How long a wait for the page polls the DOM before it fails. The page
/// itself updates within its 1 s poll period; the margin is for a loaded
/// CI machine, not a timing assertion.
const WAIT: Duration = Duration::from_secs(15);

/// The first of `candidates` (or the path in `env`) that exists.
fn binary(env: &str, candidates: &[&str]) -> Option<PathBuf> {
    if let Some(p) = std::env::var_os(env) {
        return Some(PathBuf::from(p));
    }
    candidates.iter().map(PathBuf::from).find(|p| p.exists())
}

/// A chromedriver process and a browser session on it.
pub struct Browser {
    driver: std::process::Child,
    pub client: Client,
    /// Where screenshots go; None: none are taken.
    shots: Option<PathBuf>,
    _temp: Option<tempfile::TempDir>,
}

impl Browser {
    /// Start chromedriver and a headless Chromium at 1280×800, or None
    /// (saying why) when they are not installed and `CI` is unset. Under CI
    /// a missing browser is a failure. `screenshots`: whether
    /// [`Browser::shot`] saves them.
    pub async fn start(screenshots: bool) -> Option<Browser> {
        let chromium = binary(
            "CHROMIUM",
            &["/usr/bin/chromium", "/usr/bin/chromium-browser"],
        );
        let driver = binary("CHROMEDRIVER", &["/usr/bin/chromedriver"]);
        let (Some(chromium), Some(driver)) = (chromium, driver) else {
            assert!(
                std::env::var_os("CI").is_none(),
                "CI is set but chromium / chromedriver are missing: the console's browser tests must run in CI (.ci/run installs them)"
            );
            eprintln!(
                "SKIPPED: console browser test (install Debian's chromium and chromium-driver, or set CHROMIUM and CHROMEDRIVER)"
            );
            return None;
        };
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let process = std::process::Command::new(&driver)
            .arg(format!("--port={port}"))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("start chromedriver");
        let url = format!("http://127.0.0.1:{port}");
        wait_for_driver(&url).await;
        let mut caps = serde_json::Map::new();
        caps.insert(
            "goog:chromeOptions".into(),
            json!({
                "binary": chromium,
                "args": ["--headless=new", "--no-sandbox", "--disable-gpu",
                         "--disable-dev-shm-usage", "--window-size=1280,800",
                         "--force-device-scale-factor=1", "--lang=en-GB"],
            }),
        );
        let client = ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
            .capabilities(caps)
            .connect(&url)
            .await
            .expect("a Chromium session");
        let (shots, temp) = match std::env::var_os("CONSOLE_SCREENSHOTS") {
            _ if !screenshots => (None, None),
            Some(dir) => (Some(PathBuf::from(dir)), None),
            None => {
                let t = tempfile::tempdir().unwrap();
                (Some(t.path().to_path_buf()), Some(t))
            }
        };
        if let Some(dir) = &shots {
            std::fs::create_dir_all(dir).unwrap();
        }
        Some(Browser {
            driver: process,
            client,
            shots,
            _temp: temp,
        })
    }

    /// Size the window so that the page's viewport is `width`×`height`
    /// (the window adds the browser's own frame to the viewport).
    pub async fn viewport(&self, width: u32, height: u32) {
        let frame = self
            .js("return [window.outerWidth - window.innerWidth, window.outerHeight - window.innerHeight];", vec![])
            .await;
        let dw = frame[0].as_u64().unwrap() as u32;
        let dh = frame[1].as_u64().unwrap() as u32;
        self.client
            .set_window_size(width + dw, height + dh)
            .await
            .unwrap();
    }

    /// Run `script` (a function body; `arguments` holds `args`).
    pub async fn js(&self, script: &str, args: Vec<Value>) -> Value {
        self.client.execute(script, args).await.expect(script)
    }

    /// Poll `probe` (a function body returning a value) until `accept`
    /// takes its result; panic naming `what` after [`WAIT`].
    pub async fn wait_for(
        &self,
        what: &str,
        probe: &str,
        accept: impl Fn(&Value) -> bool,
    ) -> Value {
        let start = Instant::now();
        let mut last = Value::Null;
        while start.elapsed() < WAIT {
            last = self.js(probe, vec![]).await;
            if accept(&last) {
                eprintln!("  {what}: after {:.1} s", start.elapsed().as_secs_f64());
                return last;
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        panic!("{what}: not seen within {WAIT:?}; last seen {last}");
    }

    /// Wait until the text of `css` satisfies `accept`.
    pub async fn wait_text(&self, css: &str, accept: impl Fn(&str) -> bool) -> String {
        let probe = format!(
            "const e = document.querySelector({}); return e ? e.textContent.trim() : null;",
            json!(css)
        );
        let v = self
            .wait_for(&format!("text of {css}"), &probe, |v| {
                v.as_str().is_some_and(&accept)
            })
            .await;
        v.as_str().unwrap().to_string()
    }

    pub async fn click(&self, css: &str) {
        self.client
            .wait()
            .at_most(WAIT)
            .for_element(Locator::Css(css))
            .await
            .unwrap_or_else(|e| panic!("{css}: {e}"))
            .click()
            .await
            .unwrap_or_else(|e| panic!("click {css}: {e}"));
    }

    pub async fn type_into(&self, css: &str, text: &str) {
        let e = self.client.find(Locator::Css(css)).await.expect(css);
        e.clear().await.unwrap();
        e.send_keys(text).await.unwrap();
    }

    /// Whether `css` is rendered (false when absent or hidden).
    pub async fn displayed(&self, css: &str) -> bool {
        match self.client.find(Locator::Css(css)).await {
            Ok(e) => e.is_displayed().await.unwrap(),
            Err(_) => false,
        }
    }

    /// Save a screenshot of the viewport as `name`.png.
    pub async fn shot(&self, name: &str) {
        let Some(dir) = &self.shots else {
            return;
        };
        let png = self.client.screenshot().await.expect("screenshot");
        let path = dir.join(format!("{name}.png"));
        std::fs::write(&path, png).unwrap();
        eprintln!("  screenshot {}", path.display());
    }

    pub async fn close(mut self) {
        let _ = self.client.clone().close().await;
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.driver.kill();
    }
}

/// Wait until chromedriver answers `GET /status` as ready.
async fn wait_for_driver(url: &str) {
    let http = reqwest::Client::new();
    for _ in 0..100 {
        if let Ok(r) = http.get(format!("{url}/status")).send().await
            && let Ok(v) = r.json::<Value>().await
            && v["value"]["ready"] == true
        {
            return;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    panic!("chromedriver did not become ready at {url}");
}
