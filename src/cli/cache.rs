//! `warpbench cache`: where the pre-processed cache is and what it holds
//! (entries, size, hits); `--clear` empties it, `--cache-max-mb` shrinks it.

use anyhow::{Context, Result};
use clap::Args;

use crate::io::prep_cache::PrepCache;

#[derive(Debug, Args)]
pub struct CacheCommandArgs {
    /// Delete every pre-processed session in the cache, and its index.
    #[arg(long, conflicts_with = "cache_max_mb")]
    pub clear: bool,
    /// The cache's folder (default: the user's cache folder,
    /// $XDG_CACHE_HOME/warpbench/prep, i.e. ~/.cache/warpbench/prep).
    #[arg(long, value_name = "DIR")]
    pub cache_dir: Option<std::path::PathBuf>,
    /// Delete the least recently used sessions until the cache fits MB MiB
    /// (loads keep it within their own --cache-max-mb, 1024 by default).
    #[arg(long, value_name = "MB")]
    pub cache_max_mb: Option<u64>,
}

fn mb(bytes: u64) -> f64 {
    bytes as f64 / f64::from(1 << 20)
}

/// `warpbench cache`.
pub fn cache_command(args: &CacheCommandArgs) -> Result<()> {
    let mut cache = PrepCache::chosen(false, args.cache_dir.as_deref())
        .context("no cache folder: the system names no home folder (use --cache-dir)")?;
    if args.clear {
        let (files, bytes) = cache.clear()?;
        println!(
            "cleared {}: {files} file(s), {:.1} MiB",
            cache.dir().display(),
            mb(bytes)
        );
        return Ok(());
    }
    if let Some(max_mb) = args.cache_max_mb {
        cache = cache.with_max_bytes(max_mb.saturating_mul(1 << 20));
        let evicted = cache.shrink()?;
        println!(
            "{}: {evicted} least recently used session(s) deleted to fit {max_mb} MiB",
            cache.dir().display()
        );
    }
    let summary = cache.summary()?;
    println!(
        "{}: {} pre-processed session(s), {:.1} MiB, {} hit(s); {} session file(s) indexed by their metadata \
         (warpbench cache --clear empties it)",
        cache.dir().display(),
        summary.entries,
        mb(summary.bytes),
        summary.hits,
        summary.sessions_indexed,
    );
    Ok(())
}
