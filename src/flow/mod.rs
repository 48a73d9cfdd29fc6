//! The carrier phase: incompressible PISO/PIMPLE (icoFoam, pimpleFoam, DPMFoam forms).
