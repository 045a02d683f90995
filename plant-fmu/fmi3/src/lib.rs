//! The plant FMU's shared library for FMI 3.0: the fmi3 functions of [`EsaaPlant`]. Nothing
//! links this crate: its C symbols would clash with another FMU's.

use esaa_plant::esaa::EsaaPlant;

esaa_fmi_export::export_fmi3!(EsaaPlant);
