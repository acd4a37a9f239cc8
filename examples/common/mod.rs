//! The `key=value` command line of the examples.
use std::collections::HashMap;

pub struct Args(pub HashMap<String, String>);

impl Args {
    /// `key=value` pairs from the command line (panics on anything else: these are tools).
    pub fn parse() -> Args {
        let mut kv = HashMap::new();
        for a in std::env::args().skip(1) {
            let (k, v) = a.split_once('=').expect("key=value");
            kv.insert(k.to_string(), v.to_string());
        }
        Args(kv)
    }

    /// The comma-separated numbers of `key`, or of `default` when it is not given.
    pub fn list(&self, key: &str, default: &str) -> Vec<f64> {
        self.0
            .get(key)
            .map(|s| s.as_str())
            .unwrap_or(default)
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect()
    }
}
