/*---------------------------------------------------------------------------*\
    demPimpleFoam: CFD-DEM coupling of OpenFOAM v1912 with the rust-dem library.
    License: GPL-3.0-or-later (as OpenFOAM).

Application
    demPimpleFoam

Group
    grpLagrangianSolvers

Description
    Transient incompressible solver for a fluid carrying discrete particles
    (CFD-DEM), derived from pimpleFoam. The particles live in the rust-dem
    library, called each time step through its C ABI (demCoupling).

    Fluid equations (physics.md section 1, "model A"):
        d(alpha)/dt + div(alpha U) = 0
        d(alpha U)/dt + div(alpha U U) - div(alpha nuEff grad U)
            = -alpha grad p - Ksl/rho (U - Us) - fExplicit/rho
    with the phase-weighted k-epsilon model of DPMFoam and an optional
    laminar switch below a set bulk Reynolds number.

    Settings: constant/demProperties.

\*---------------------------------------------------------------------------*/

#include "fvCFD.H"
#include "singlePhaseTransportModel.H"
#include "PhaseIncompressibleTurbulenceModel.H"
#include "pimpleControl.H"
#include "demCoupling.H"
#include "plugMonitor.H"
#include "faceConductance.H"
#include "fvOptions.H"

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

int main(int argc, char *argv[])
{
    // In a decomposed run the DEM runs on the first rank while the others
    // wait for its fields; Open MPI's waiting spins a core unless told to
    // yield it (to the DEM's threads). Before MPI starts (argList), and only
    // if the user has not set it.
    ::setenv("OMPI_MCA_mpi_yield_when_idle", "1", 0);

    argList::addNote
    (
        "Transient incompressible solver for fluid-particle flows, coupled"
        " to the rust-dem discrete element library (CFD-DEM)."
    );

    #include "postProcess.H"

    #include "addCheckCaseOptions.H"
    #include "setRootCaseLists.H"
    #include "createTime.H"
    #include "createMesh.H"
    #include "createControl.H"
    #include "createTimeControls.H"
    #include "createFields.H"
    #include "initContinuityErrs.H"

    turbulence->validate();

    plugMonitor monitor(mesh, dem, p);

    // The model's turbulent viscosity, which the laminar switch sets to zero
    // below its Reynolds number (the model hands it out read-only; null for
    // a laminar model). validate() recomputes nut from k and epsilon: apply
    // the switch again so that a restarted run continues exactly as it
    // stopped.
    volScalarField* nutPtr =
        mesh.getObjectPtr<volScalarField>(turbulence->nut()().name());
    dem.laminarSwitch(alphaPhi, laminarTransport.nu()(), nutPtr);

    Info<< "\nStarting time loop\n" << endl;

    while (runTime.run())
    {
        #include "readTimeControls.H"
        #include "CourantNo.H"
        #include "setDeltaT.H"

        ++runTime;

        Info<< "Time = " << runTime.timeName() << nl << endl;

        #include "couplingStep.H"

        // --- Pressure-velocity PIMPLE corrector loop
        while (pimple.loop())
        {
            #include "UEqn.H"

            // --- Pressure corrector loop
            while (pimple.correct())
            {
                #include "pEqn.H"
            }

            if (pimple.turbCorr())
            {
                laminarTransport.correct();
                turbulence->correct();
                dem.laminarSwitch(alphaPhi, laminarTransport.nu()(), nutPtr);
            }
        }

        // Mean velocity, pressure drop, deposits, blockage (postProcessing/plugMonitor)
        // With concurrentDem the particles' step ran beside the fluid
        // solve: wait for it (nothing to do otherwise)
        dem.finish();

        if (monitor.update(alphaPhi, p, rho))
        {
            runTime.writeAndEnd();
            dem.write();
        }
        else
        {
            // The fields first, the DEM state last: a time folder with
            // dem/state.json is complete (a run killed while writing leaves
            // a folder without it, which a restart refuses and
            // Allrun --restart skips).
            runTime.write();
            dem.write();
        }

        runTime.printExecutionTime(Info);
    }

    Info<< "End\n" << endl;

    return 0;
}


// ************************************************************************* //
