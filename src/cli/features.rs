//! `hexcal features`: the probed features of a CMM export (features CSV, DMIS, CALYPSO,
//! QIF), converted to mm and printed as a features CSV on stdout, to see what hexcal reads
//! from a file before building frames from it.

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

use hexcal::io;

#[derive(Args, Debug)]
pub struct FeaturesArgs {
    /// A features CSV, DMIS output, CALYPSO table or QIF results file (the format is found
    /// from the content).
    pub file: PathBuf,
    /// Also list the statements that were skipped (DMIS, QIF), on stderr.
    #[arg(long)]
    pub list_skipped: bool,
}

pub fn run(a: FeaturesArgs) -> Result<()> {
    let file = io::features::read_features(&a.file)?;
    use io::features::FeatureFormat;
    let skipped = if matches!(file.format, FeatureFormat::Dmis | FeatureFormat::Qif) {
        format!(", {} other statements skipped", file.skipped.len())
    } else {
        String::new()
    };
    eprintln!(
        "read {} features from {} ({:?}{skipped})",
        file.features.len(),
        a.file.display(),
        file.format,
    );
    if a.list_skipped {
        for (line, what) in &file.skipped {
            eprintln!("skipped {}:{line}: {what}", a.file.display());
        }
    }
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let written =
        io::features::write_features_csv(&mut out, &file.features).and_then(|()| out.flush());
    match written {
        // A closed pipe (`hexcal features f.dmo | head`) is not an error.
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            bail!("cannot write the features to stdout: {e}")
        }
        _ => Ok(()),
    }
}
