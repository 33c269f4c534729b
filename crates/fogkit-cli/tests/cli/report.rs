//! `fogkit report`: the page's content against `compensate --report` and
//! `allan --json` on the same input, its self-containment, its rendering
//! in a real browser (headless Chromium), and the bad inputs.

use super::common::*;
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The paper-like recording of the issue: 600 s at 100 Hz, seed 1, `r.csv`.
fn simulate(dir: &Path) {
    ok(
        dir,
        &[
            "simulate",
            "--preset",
            "paper",
            "--duration",
            "600",
            "--sample-rate",
            "100",
            "--seed",
            "1",
            "-o",
            "r.csv",
        ],
    );
}

/// The page's `data-key="K" data-value="V"` pairs, in order.
fn data_values(html: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find("data-key=\"") {
        rest = &rest[i + 10..];
        let end = rest.find('"').expect("closed data-key");
        let key = rest[..end].to_string();
        rest = &rest[end + 1..];
        let v = rest
            .strip_prefix(" data-value=\"")
            .unwrap_or_else(|| panic!("data-key {key:?} is followed by its data-value"));
        let end = v.find('"').expect("closed data-value");
        out.push((key, v[..end].to_string()));
        rest = &v[end + 1..];
    }
    out
}

/// `v` at the dotted path `key` (`raw.mean`).
fn at<'a>(v: &'a Value, key: &str) -> &'a Value {
    key.split('.').fold(v, |v, k| &v[k])
}

/// A page value equals a JSON value exactly (both write the shortest
/// round-trip text of the f64). The page's text is parsed by serde_json
/// as the JSON's is: without its `float_roundtrip` feature serde_json may
/// read a number 1 ulp off, the same way for the same text.
fn assert_same(page: &str, json: &Value, what: &str) {
    match json {
        Value::Null => assert_eq!(page, "null", "{what}: the page has {page}, the JSON null"),
        v => {
            let want = v
                .as_f64()
                .unwrap_or_else(|| panic!("{what}: {v} is a number"));
            let got: f64 = serde_json::from_str(page)
                .ok()
                .unwrap_or_else(|| panic!("{what}: {page:?} is a number"));
            assert_eq!(got, want, "{what}: page {got} vs JSON {want}");
        }
    }
}

const FORBIDDEN: [&str; 7] = [
    "http:", "https:", "src=", "href=", "url(", "<link", "<script",
];

#[test]
fn page_has_every_section_and_the_numbers_of_compensate_and_allan() {
    let d = tmp();
    simulate(d.path());
    let p = d.path();
    let r = ok(
        p,
        &[
            "report", "r.csv", "--scale", "34000", "--lat", "39.9", "-o", "rep.html",
        ],
    );
    assert!(
        r.stderr.contains("fogkit report: r.csv: 60000 samples") && r.stderr.contains("rep.html"),
        "a summary line on standard error: {}",
        r.stderr
    );
    ok(
        p,
        &[
            "compensate",
            "r.csv",
            "--scale",
            "34000",
            "-o",
            "out.csv",
            "--report",
            "c.json",
            "-q",
        ],
    );
    ok(
        p,
        &[
            "allan",
            "r.csv",
            "--scale",
            "34000",
            "--json",
            "fit.json",
            "-o",
            "curve.csv",
            "-q",
        ],
    );
    let html = fs::read_to_string(p.join("rep.html")).expect("the report is UTF-8");
    let comp = json(&p.join("c.json"));
    let fit = json(&p.join("fit.json"));

    // one HTML document
    assert!(
        html.starts_with("<!DOCTYPE html>\n<html lang=\"en\">"),
        "{}",
        &html[..80]
    );
    assert!(html.ends_with("</html>\n"));
    for tag in ["<html", "</html>", "<head>", "<body", "</body>", "<title>"] {
        assert_eq!(html.matches(tag).count(), 1, "one {tag}");
    }
    assert!(html.contains("<meta charset=\"utf-8\">"));
    // every section
    for id in [
        "key-results",
        "record",
        "table1",
        "table1-stats",
        "outliers",
        "outlier-list",
        "bias",
        "bias-table",
        "earth-rate",
        "allan",
        "fig-allan",
        "noise-terms",
        "fit-goodness",
        "warnings",
        "allan-curve",
        "figures",
        "fig1_raw",
        "fig2_trend",
        "fig3_compensated",
        "fig4_overlay",
        "footer",
    ] {
        assert!(html.contains(&format!("id=\"{id}\"")), "section {id}");
    }
    for text in [
        "1.6 MB (1599328 bytes)",
        "600 s (60000 samples at 100 Hz); timestamps 0 s to 599.99 s",
        "<tr><th>Gaps</th><td>none</td></tr>",
        "<tr><th>Missing samples</th><td>none</td></tr>",
        "100 Hz <span class=\"note\">(from the time column",
        "D = 34000 LSB/(°/s)",
        "<code>despike:hampel:15:4.5</code>",
        "<code>detrend:segmented:1500</code>",
        "<code>smooth:sg5:1</code>",
        "40 segments",
        "The first 10 of",
        "Fit goodness",
        "not supported: ",
        "the record looks spiky",
    ] {
        assert!(html.contains(text), "the page says {text:?}");
    }
    // figures inline, nothing outside the file
    assert_eq!(html.matches("<svg").count(), 5, "5 inline SVG figures");
    let lower = html.to_ascii_lowercase();
    for f in FORBIDDEN {
        assert!(!lower.contains(f), "self-contained: no {f:?}");
    }
    // the command and the version
    let version = env!("CARGO_PKG_VERSION");
    assert!(html.contains(&format!("fogkit {version}")));
    assert!(
        html.contains(" report r.csv --scale 34000 --lat 39.9 -o rep.html</code></pre>"),
        "the command"
    );
    assert!(html.contains(" UTC"), "the date");

    // the numbers: each is compensate --report's, allan --json's, or the Earth rate
    let values = data_values(&html);
    let mut checked = std::collections::BTreeSet::new();
    for (key, v) in &values {
        let (src, path) = match key.split_once('.') {
            Some(("fit", rest)) => (&fit, rest),
            Some(("bias", rest)) => (&fit, rest),
            _ => (&comp, key.as_str()),
        };
        match key.as_str() {
            "earth_vertical_deg_h" => {
                assert_close(
                    v.parse().unwrap(),
                    15.041067 * 39.9f64.to_radians().sin(),
                    1e-12,
                    key,
                );
            }
            "earth_horizontal_deg_h" => {
                assert_close(
                    v.parse().unwrap(),
                    15.041067 * 39.9f64.to_radians().cos(),
                    1e-12,
                    key,
                );
            }
            k if k.starts_with("bias_compensated.") => {
                // the bias of the compensated record is its mean
                if k.ends_with("bias_input_units") {
                    assert_close(v.parse().unwrap(), f(&comp["compensated"]["mean"]), 1e-9, k);
                }
            }
            _ => {
                let j = at(src, path);
                assert!(!j.is_null() || v == "null", "{key}: in the JSON");
                assert!(
                    j.is_number() || j.is_null(),
                    "{key}: {j} is a number in the JSON"
                );
                assert_same(v, j, key);
            }
        }
        checked.insert(key.clone());
    }
    for k in [
        "raw.mean",
        "raw.std",
        "raw.variance",
        "raw.min",
        "raw.max",
        "compensated.mean",
        "compensated.std",
        "compensated.variance",
        "compensated.min",
        "compensated.max",
        "raw_deg_h.mean",
        "raw_deg_h.variance",
        "compensated_deg_h.std",
        "compensated_deg_h.max",
        "variance_reduction",
        "outliers",
        "outliers_positive",
        "outliers_negative",
        "bias.bias_deg_h",
        "bias.bias_stability_deg_h",
        "bias.bias_stability_100s_deg_h",
        "fit.quantization_deg",
        "fit.arw_deg_sqrt_h",
        "fit.bias_instability_deg_h",
        "fit.rrw_deg_h_sqrt_h",
        "fit.rate_ramp_deg_h2",
        "fit.fit_goodness.reduced_chi2",
        "earth_vertical_deg_h",
        "earth_horizontal_deg_h",
    ] {
        assert!(checked.contains(k), "the page shows {k}");
    }
    // what this record gives: ARW supported (with bounds), the rest not
    assert!(fit["arw_deg_sqrt_h"].is_number());
    let arw_lo = crate_sig(f(&fit["arw_deg_sqrt_h_lo"]));
    assert!(html.contains(&arw_lo), "the ARW lower bound {arw_lo}");
    assert!(comp["outliers"].as_u64().unwrap() > 10);
}

/// The page's 6-significant-digit text of `v` (plain in this range).
fn crate_sig(v: f64) -> String {
    let e = v.abs().log10().floor() as i32;
    let d = (5 - e).max(0) as usize;
    let s = format!("{v:.d$}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[test]
fn detrend_flag_gives_compensate_s_table_1() {
    let d = tmp();
    simulate(d.path());
    let p = d.path();
    ok(
        p,
        &[
            "report",
            "r.csv",
            "--scale",
            "34000",
            "--detrend",
            "lsq",
            "--segment",
            "3000",
            "-o",
            "rep.html",
            "-q",
        ],
    );
    ok(
        p,
        &[
            "compensate",
            "r.csv",
            "--scale",
            "34000",
            "--detrend",
            "lsq",
            "--segment",
            "3000",
            "-o",
            "out.csv",
            "--report",
            "c.json",
            "-q",
        ],
    );
    let html = fs::read_to_string(p.join("rep.html")).unwrap();
    let comp = json(&p.join("c.json"));
    assert!(html.contains("<code>detrend:lsq:3000</code>"));
    assert!(html.contains("20 segments"));
    let mut n = 0;
    for (key, v) in data_values(&html) {
        if key.starts_with("raw") || key.starts_with("compensated") || key == "variance_reduction" {
            assert_same(&v, at(&comp, &key), &key);
            n += 1;
        }
    }
    assert_eq!(n, 21, "Table 1 (5 x 4) and the variance reduction");
}

#[test]
fn unknown_unit_reports_in_input_units_and_says_so() {
    let d = tmp();
    let p = d.path();
    // no time column: the rate comes from --sample-rate; any output name
    write_rate_csv(p, "rec.csv", &signal(4000, 3, &[100, 2000]));
    ok(
        p,
        &[
            "report",
            "rec.csv",
            "--sample-rate",
            "50",
            "-o",
            "rep.txt",
            "-q",
        ],
    );
    let html = fs::read_to_string(p.join("rep.txt")).unwrap();
    assert!(html.contains("unit unknown: give --scale"));
    assert!(html.contains("(from --sample-rate)"));
    assert!(html.contains("none detectable (no time column)"));
    assert!(html.contains("80 s"), "4000 samples at 50 Hz");
    let keys: Vec<String> = data_values(&html).into_iter().map(|(k, _)| k).collect();
    assert!(
        keys.iter()
            .all(|k| !k.contains("deg_h") || k.contains("input_units")),
        "{keys:?}"
    );
    assert!(keys.contains(&"fit.arw_deg_sqrt_h_input_units".to_string()));
    assert!(keys.contains(&"bias.bias_input_units".to_string()));
    assert!(!html.contains("°/h)</th>"), "no deg/h columns");
    assert_eq!(html.matches("<svg").count(), 5);
}

#[test]
fn gaps_and_missing_samples_are_listed() {
    let d = tmp();
    let p = d.path();
    let x = signal(3000, 9, &[]);
    let mut text = String::from("t,rate\n");
    for (i, v) in x.iter().enumerate() {
        if (1000..1020).contains(&i) {
            continue; // a gap of 20 samples
        }
        let cell = if i == 2000 { String::new() } else { num(*v) };
        text.push_str(&format!("{},{cell}\n", num(i as f64 / 100.0)));
    }
    write(p, "gap.csv", text);
    let r = ok(
        p,
        &[
            "report",
            "gap.csv",
            "--missing",
            "interpolate",
            "--scale",
            "34000",
            "-o",
            "rep.html",
        ],
    );
    assert!(r.stderr.contains("note: gap.csv: "), "{}", r.stderr);
    let html = fs::read_to_string(p.join("rep.html")).unwrap();
    assert!(
        html.contains("<tr><th>Gaps</th><td>1 (the first at line 1002); about 20 samples missing in them</td></tr>"),
        "{}",
        &html[html.find("<tr><th>Gaps").unwrap()..][..200]
    );
    assert!(html.contains("<tr><th>Missing samples</th><td>1 interpolated</td></tr>"));
    assert!(html.contains("2980 samples at 100 Hz"));
    assert!(html.contains("id=\"gap-warning\">the record has 1 gap in its timestamps"));
}

#[test]
fn names_and_command_are_escaped() {
    let d = tmp();
    let p = d.path();
    let name = "a<b>&'c\".csv";
    write_t_rate_csv(p, name, &signal(3000, 4, &[500]), 100.0);
    ok(
        p,
        &["report", name, "--scale", "34000", "-o", "rep.html", "-q"],
    );
    let html = fs::read_to_string(p.join("rep.html")).unwrap();
    assert!(!html.contains("a<b>"), "the name is escaped everywhere");
    assert!(html.contains("<code>a&lt;b&gt;&amp;&#39;c&quot;.csv</code>"));
    // shell-quoted, then escaped
    assert!(
        html.contains(
            " report &#39;a&lt;b&gt;&amp;&#39;\\&#39;&#39;c&quot;.csv&#39; --scale 34000"
        ),
        "the command: {}",
        &html[html.find("<pre class").unwrap()..]
    );
}

#[test]
fn report_to_standard_output() {
    let d = tmp();
    let p = d.path();
    write_t_rate_csv(p, "rec.csv", &signal(2000, 5, &[]), 10.0);
    let r = ok(
        p,
        &["report", "rec.csv", "--unit", "deg/s", "-o", "-", "-q"],
    );
    let html = r.stdout_str();
    assert!(html.starts_with("<!DOCTYPE html>") && html.ends_with("</html>\n"));
    assert_eq!(listing(p).len(), 1, "nothing written beside the input");
}

// ---------------------------------------------------------------- browser

/// Headless Chromium: on PATH, else Debian's `/usr/bin/chromium`.
fn chromium() -> PathBuf {
    let on_path = std::env::var_os("PATH").and_then(|path| {
        std::env::split_paths(&path)
            .map(|d| d.join("chromium"))
            .find(|c| c.is_file())
    });
    let c = on_path.unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"));
    assert!(
        c.is_file(),
        "the browser test needs Chromium (Debian package `chromium`, /usr/bin/chromium), which is \
         not installed: `.ci/run` installs it (apt-get install chromium); not skipping"
    );
    c
}

/// Run `cmd` for at most `secs` seconds; its standard output and error.
fn output_within(mut cmd: Command, secs: u64) -> (bool, String, String) {
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("chromium starts");
    let (mut out, mut err) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let t_out = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut out, &mut s).ok();
        s
    });
    let t_err = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut err, &mut s).ok();
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break Some(s);
        }
        if start.elapsed() > Duration::from_secs(secs) {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let (o, e) = (t_out.join().unwrap(), t_err.join().unwrap());
    (status.is_some_and(|s| s.success()), o, e)
}

/// Records errors and, on load, each SVG's size and the resources fetched
/// into `<body data-result>`.
const PROBE: &str = r#"<script>
(function () {
  var errors = [];
  window.addEventListener('error', function (e) {
    var t = e.target && e.target !== window ? (e.target.outerHTML || String(e.target)).slice(0, 200) : '';
    errors.push(String(e.message || t || 'error'));
  }, true);
  var ce = console.error;
  console.error = function () {
    errors.push(Array.prototype.join.call(arguments, ' '));
    return ce.apply(console, arguments);
  };
  window.addEventListener('load', function () {
    var svgs = Array.prototype.map.call(document.querySelectorAll('svg'), function (s) {
      var r = s.getBoundingClientRect();
      return { w: r.width, h: r.height };
    });
    document.body.setAttribute('data-result', JSON.stringify({
      errors: errors,
      svgs: svgs,
      resources: performance.getEntriesByType('resource').length,
      scrollWidth: document.documentElement.scrollWidth,
      innerWidth: window.innerWidth
    }));
  });
})();
</script>"#;

fn unescape_attr(s: &str) -> String {
    s.replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&#39;", "'")
        .replace("&nbsp;", "\u{a0}")
        .replace("&amp;", "&")
}

#[test]
fn renders_in_headless_chromium_without_errors() {
    let browser = chromium();
    let d = tmp();
    simulate(d.path());
    let p = d.path();
    ok(
        p,
        &[
            "report", "r.csv", "--scale", "34000", "--lat", "39.9", "-o", "rep.html", "-q",
        ],
    );
    let html = fs::read_to_string(p.join("rep.html")).unwrap();
    assert!(!html.contains("<script"), "the report itself has no script");
    let probed = html.replacen("<head>", &format!("<head>\n{PROBE}"), 1);
    assert_ne!(probed, html, "the probe is injected");
    let copy = p.join("copy.html");
    fs::write(&copy, probed).unwrap();
    let mut cmd = Command::new(&browser);
    cmd.arg("--headless")
        .arg("--no-sandbox")
        .arg("--disable-gpu")
        .arg(format!("--user-data-dir={}", p.join("profile").display()))
        .arg("--window-size=1280,900")
        .arg("--dump-dom")
        .arg("--virtual-time-budget=3000")
        .arg(format!("file://{}", copy.display()))
        .current_dir(p);
    let (success, dom, stderr) = output_within(cmd, 180);
    assert!(success, "chromium ran: {stderr}");
    let start = dom.find("data-result=\"").unwrap_or_else(|| {
        panic!(
            "the probe wrote its result: stderr {stderr}; DOM head {}",
            &dom[..dom.len().min(500)]
        )
    }) + 13;
    let end = start + dom[start..].find('"').expect("closed attribute");
    let result: Value = serde_json::from_str(&unescape_attr(&dom[start..end]))
        .unwrap_or_else(|e| panic!("the probe's JSON: {e}: {}", &dom[start..end]));
    assert_eq!(result["errors"], serde_json::json!([]), "no errors");
    assert_eq!(result["resources"], 0, "nothing fetched");
    let svgs = result["svgs"].as_array().expect("svg sizes");
    assert_eq!(svgs.len(), 5, "5 figures: {svgs:?}");
    for s in svgs {
        let (w, h) = (f(&s["w"]), f(&s["h"]));
        assert!(w > 100.0 && h > 100.0, "every figure has a real size: {s}");
        assert!(w <= 1280.0, "a figure fits the window: {s}");
    }
    assert!(
        f(&result["scrollWidth"]) <= f(&result["innerWidth"]),
        "no horizontal scrolling: {result}"
    );
}

// ---------------------------------------------------------------- bad input

#[test]
fn bad_inputs_exit_2_with_one_line_and_no_output() {
    let d = tmp();
    let p = d.path();
    write_rate_csv(p, "rate.csv", &signal(3000, 6, &[]));
    write_t_rate_csv(p, "rec.csv", &signal(3000, 7, &[]), 100.0);
    write_t_rate_csv(p, "short.csv", &signal(10, 8, &[]), 100.0);
    write(p, "empty.csv", "t,rate\n");
    write(p, "broken.csv", "t,rate\n0,1\n0.01,x\n");
    fs::create_dir(p.join("dir")).unwrap();
    bad(
        p,
        &["report", "rate.csv", "-o", "rep.html"],
        &["rate.csv", "no sample rate", "--sample-rate"],
    );
    for lat in [
        "--lat=91",
        "--lat=-90.5",
        "--lat=nan",
        "--lat=inf",
        "--lat=-inf",
    ] {
        bad(
            p,
            &["report", "rec.csv", lat, "-o", "rep.html"],
            &["--lat", "-90 to 90"],
        );
    }
    bad(
        p,
        &["report", "short.csv", "-o", "rep.html"],
        &["short.csv", "10 samples", "too short", "at least 15"],
    );
    bad(
        p,
        &["report", "empty.csv", "-o", "rep.html"],
        &["empty.csv"],
    );
    bad(
        p,
        &["report", "broken.csv", "-o", "rep.html"],
        &["broken.csv:3", "expected a number"],
    );
    bad(
        p,
        &["report", "missing.csv", "-o", "rep.html"],
        &["missing.csv", "cannot open"],
    );
    bad(
        p,
        &["report", "rec.csv", "-o", "dir"],
        &["dir", "is a directory"],
    );
    bad(
        p,
        &["report", "rec.csv", "--segment", "2", "-o", "rep.html"],
        &["--segment"],
    );
    bad(
        p,
        &["report", "rec.csv", "--scale", "0", "-o", "rep.html"],
        &["--scale"],
    );
    bad(
        p,
        &[
            "report",
            "rate.csv",
            "--sample-rate",
            "-1",
            "-o",
            "rep.html",
        ],
        &["--sample-rate"],
    );
    // -o is required (clap's usage error)
    let r = run(p, &["report", "rec.csv"]);
    assert_eq!(r.code, Some(2));
    assert!(r.stderr.contains("--output"), "{}", r.stderr);
}

#[test]
fn help_shows_examples() {
    let d = tmp();
    let r = ok(d.path(), &["report", "--help"]);
    let text = r.stdout_str();
    assert!(text.contains("Examples:\n  fogkit report "), "{text}");
    for flag in [
        "--detrend",
        "--segment",
        "--lat",
        "--scale",
        "--sample-rate",
    ] {
        assert!(text.contains(flag), "{flag} in --help");
    }
}
