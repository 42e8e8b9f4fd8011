/*---------------------------------------------------------------------------*\
    demPimpleFoam: CFD-DEM coupling of OpenFOAM v1912 with the rust-dem library.
    License: GPL-3.0-or-later (as OpenFOAM).

Class
    Foam::plugMonitor

Description
    What a plugging study watches, measured on the fluid once per CFD step
    and handed to the DEM's plug monitor (rust-dem/src/monitor.rs), which
    writes postProcessing/plugMonitor/<start>/plugMonitor.dat and the
    blockage time into postProcessing/plugMonitor/summary.json:
    - the mean flow velocity: fluid flux (alphaPhi) through 'patch' / its area;
    - the pressure drop between the two 'pressurePatches', area-averaged, [Pa];
    - a one-line progress report in the log every 'progressInterval' wall s;
    - the blockage message, and the end of the run when 'stopWhenBlocked'.

    Inlet calibration (optional): during the fluid-only start-up the total
    pressure p0 of 'patch' (a totalPressure condition) is adjusted until the
    mean velocity is 'meanVelocity'. Every 'interval' seconds of simulated
    time, with U the mean velocity averaged over that interval,
        p0 <- p0 (meanVelocity/U)^(2 relaxation)
    (for a developed pipe flow the pressure drop goes as U^2). It stops at
    'until' (default: the start of injection); p0 then stays fixed, so the
    flow slows as the particles block it, as in the paper. p0 is written
    with p at every write time, so a run restarted from the start-up reuses
    it; each update is logged and appended to
    postProcessing/plugMonitor/calibration.dat.

    \verbatim
    monitor                         // in constant/demProperties
    {
        patch           inlet;
        pressurePatches (inlet outlet);
        blockedFraction 0.1;
        window          0.02;
        stopWhenBlocked yes;
        depositSpeed    0.01;
        progressInterval 10;
        calibration
        {
            meanVelocity 0.39;
            interval    0.05;
            relaxation  0.5;
        }
    }
    \endverbatim

SourceFiles
    plugMonitor.C

\*---------------------------------------------------------------------------*/

#ifndef plugMonitor_H
#define plugMonitor_H

#include "fvCFD.H"
#include "demCoupling.H"
#include <chrono>

namespace Foam
{

/*---------------------------------------------------------------------------*\
                         Class plugMonitor Declaration
\*---------------------------------------------------------------------------*/

class plugMonitor
{
    // Private data

        const fvMesh& mesh_;
        demCoupling& dem_;

        //- False when demProperties has no 'monitor' dictionary
        bool active_;

        //- Mean-velocity patch and the two pressure patches (-1: none)
        label patchi_;
        label upstreami_;
        label downstreami_;

        //- Calibration settings (targetU_ <= 0: off)
        scalar targetU_;
        scalar interval_;
        scalar relaxation_;
        scalar until_;

        //- Calibration running averages over the current interval
        scalar sumU_;
        label nU_;
        scalar intervalStart_;

        //- Wall clock of the run's start and of the last progress line
        std::chrono::steady_clock::time_point wallStart_;
        scalar lastProgress_;

        //- Simulated time of the last progress line
        scalar lastProgressTime_;


    // Private Member Functions

        label patchID(const dictionary& d, const word& name) const;

        //- Adjust p0 of the calibrated patch from the last interval
        void calibrate(volScalarField& p, scalar U, scalar rho);


public:

    // Constructors

        //- Read the 'monitor' dictionary of the DEM's demProperties
        plugMonitor(const fvMesh& mesh, demCoupling& dem, const volScalarField& p);


    // Member Functions

        //- Measure, report, calibrate; true when the run should end now
        bool update
        (
            const surfaceScalarField& alphaPhi,
            volScalarField& p,
            const dimensionedScalar& rho
        );
};


} // End namespace Foam

#endif

// ************************************************************************* //
