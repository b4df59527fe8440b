//! `sppm plot`: error against run time of reports.

use std::path::{Path, PathBuf};

use super::{CliError, CliResult, MetricArg};
use sppm::output::{plot_reports, PlotMetric, Report};

pub(crate) fn plot(paths: &[PathBuf], output: &Path, metric: MetricArg) -> CliResult {
    if paths.is_empty() {
        return Err(CliError::NoReports.into());
    }
    let reports = paths
        .iter()
        .map(|p| Report::read_json(p))
        .collect::<Result<Vec<_>, _>>()?;
    let metric = match metric {
        MetricArg::RelRmse => PlotMetric::RelRmse,
        MetricArg::Rmse => PlotMetric::Rmse,
    };
    plot_reports(&reports, output, metric)?;
    eprintln!("wrote {}", output.display());
    Ok(())
}
