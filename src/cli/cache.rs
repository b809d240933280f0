//! `warpbench cache`: where the pre-processed cache is and what it holds;
//! `--clear` empties it.

use anyhow::{Context, Result};
use clap::Args;

use crate::io::prep_cache::PrepCache;

#[derive(Debug, Args)]
pub struct CacheCommandArgs {
    /// Delete every pre-processed session in the cache.
    #[arg(long)]
    pub clear: bool,
    /// The cache's folder (default: the user's cache folder,
    /// $XDG_CACHE_HOME/warpbench/prep, i.e. ~/.cache/warpbench/prep).
    #[arg(long, value_name = "DIR")]
    pub cache_dir: Option<std::path::PathBuf>,
}

/// `warpbench cache`.
pub fn cache_command(args: &CacheCommandArgs) -> Result<()> {
    let cache = PrepCache::chosen(false, args.cache_dir.as_deref())
        .context("no cache folder: the system names no home folder (use --cache-dir)")?;
    if args.clear {
        let (files, bytes) = cache.clear()?;
        println!(
            "cleared {}: {files} file(s), {:.1} MB",
            cache.dir().display(),
            bytes as f64 / 1e6
        );
    } else {
        let (files, bytes) = cache.usage()?;
        println!(
            "{}: {files} pre-processed session(s), {:.1} MB (warpbench cache --clear empties it)",
            cache.dir().display(),
            bytes as f64 / 1e6
        );
    }
    Ok(())
}
