//! The controller FMU's shared library for FMI 3.0: the fmi3 functions of [`ControllerFmu`].
//! Nothing links this crate: its C symbols would clash with another FMU's.

use esaa_controller_fmu::ControllerFmu;

esaa_fmi_export::export_fmi3!(ControllerFmu);
