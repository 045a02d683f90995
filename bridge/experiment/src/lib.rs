//! Experiments on disk, for every face of esaa (the `esaa` command today): results folders that
//! are whole or absent and prove what they hold ([`folder`]), a run's files ([`results`];
//! a sweep's traces also in Parquet, [`columnar`]),
//! sweeps over a base scenario ([`sweep`]), their statistics over seeds ([`stats`]), the paper's
//! claims as paired tests ([`claims`]), the front of heating against tracking ([`front`]) and
//! the plots ([`plot`]). The command line is a shell of arguments and exit codes around it.

pub mod claims;
pub mod columnar;
pub mod folder;
pub mod front;
pub mod plot;
pub mod results;
pub mod stats;
pub mod sweep;
