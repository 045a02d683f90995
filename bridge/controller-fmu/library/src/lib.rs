//! The controller FMU's shared library: the FMI 2.0 functions of [`ControllerFmu`]. Nothing
//! links this crate: its C symbols would clash with the plant's.

use esaa_controller_fmu::ControllerFmu;

esaa_fmi_export::export_fmi2!(ControllerFmu);
