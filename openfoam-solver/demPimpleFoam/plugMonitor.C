/*---------------------------------------------------------------------------*\
    demPimpleFoam: CFD-DEM coupling of OpenFOAM v1912 with the rust-dem library.
    License: GPL-3.0-or-later (as OpenFOAM).
\*---------------------------------------------------------------------------*/

#include "plugMonitor.H"
#include <iomanip>
#include <sstream>
#include "totalPressureFvPatchScalarField.H"
#include "OFstream.H"

#include <fstream>

namespace
{
    //- x to n significant digits, for messages (the files keep all digits)
    std::string sigDigits(const Foam::scalar x, const int n)
    {
        std::ostringstream os;
        os << std::setprecision(n) << x;
        return os.str();
    }
}

// * * * * * * * * * * * * * Private Member Functions  * * * * * * * * * * * //

Foam::label Foam::plugMonitor::patchID
(
    const dictionary& d,
    const word& name
) const
{
    const label id = mesh_.boundaryMesh().findPatchID(name);
    if (id < 0)
    {
        FatalIOErrorInFunction(d)
            << "monitor: patch '" << name << "' is not in the mesh; the mesh"
            << " has patches " << mesh_.boundaryMesh().names() << nl
            << exit(FatalIOError);
    }
    return id;
}


void Foam::plugMonitor::calibrate(volScalarField& p, scalar U, scalar rho)
{
    const scalar t = mesh_.time().value();
    sumU_ += U;
    ++nU_;
    if (t - intervalStart_ < interval_*(1 - 1e-9) || nU_ == 0)
    {
        return;
    }
    const scalar Uavg = sumU_/nU_;
    sumU_ = 0;
    nU_ = 0;
    intervalStart_ = t;
    if (Uavg <= SMALL)
    {
        // No flow yet (or backwards): raising p0 by the largest step allowed.
        WarningInFunction
            << "calibration: mean velocity " << Uavg << " m/s at t = " << t
            << " s; p0 doubled" << endl;
    }

    auto& pp = refCast<totalPressureFvPatchScalarField>(p.boundaryFieldRef()[patchi_]);
    scalarField& p0 = pp.p0();
    // p0 ~ U^2 for a developed flow: p0 <- p0 (target/U)^(2 relaxation),
    // limited to a factor of 2 per update.
    const scalar factor =
        Uavg > SMALL
      ? min(max(pow(targetU_/Uavg, 2*relaxation_), 0.5), 2.0)
      : 2.0;
    p0 *= factor;
    const scalar p0Mean = gAverage(p0);

    Info<< "Calibration: mean velocity " << sigDigits(Uavg, 5).c_str() << " m/s over the last "
        << sigDigits(interval_, 4).c_str() << " s (target " << sigDigits(targetU_, 5).c_str()
        << "); inlet p0 -> " << sigDigits(p0Mean, 5).c_str() << " m2/s2 ("
        << sigDigits(p0Mean*rho, 5).c_str() << " Pa)" << endl;

    if (Pstream::master())
    {
        const fileName dir = mesh_.time().globalPath()/"postProcessing"/"plugMonitor";
        mkDir(dir);
        const fileName file = dir/"calibration.dat";
        const bool fresh = !isFile(file);
        std::ofstream os(file.c_str(), std::ios::app);
        if (fresh)
        {
            os << "# inlet calibration: time, mean velocity over the interval"
               << " [m/s], target [m/s], new p0 [m2/s2], new p0 [Pa]\n";
        }
        os << t << '\t' << Uavg << '\t' << targetU_ << '\t' << p0Mean
           << '\t' << p0Mean*rho << '\n';
    }
}


// * * * * * * * * * * * * * * * * Constructors  * * * * * * * * * * * * * * //

Foam::plugMonitor::plugMonitor
(
    const fvMesh& mesh,
    demCoupling& dem,
    const volScalarField& p
)
:
    mesh_(mesh),
    dem_(dem),
    active_(dem.properties().found("monitor")),
    patchi_(-1),
    upstreami_(-1),
    downstreami_(-1),
    targetU_(-1),
    interval_(0.05),
    relaxation_(0.5),
    until_(GREAT),
    sumU_(0),
    nU_(0),
    intervalStart_(mesh.time().value()),
    wallStart_(std::chrono::steady_clock::now()),
    lastProgress_(0),
    lastProgressTime_(mesh.time().value())
{
    if (!active_)
    {
        return;
    }
    const dictionary& d = dem.properties().subDict("monitor");
    patchi_ = patchID(d, d.getOrDefault<word>("patch", "inlet"));
    if (d.found("pressurePatches"))
    {
        const wordList names(d.get<wordList>("pressurePatches"));
        if (names.size() != 2)
        {
            FatalIOErrorInFunction(d)
                << "monitor: pressurePatches needs two patch names"
                << " (upstream downstream), got " << names << nl
                << exit(FatalIOError);
        }
        upstreami_ = patchID(d, names[0]);
        downstreami_ = patchID(d, names[1]);
    }

    if (d.found("calibration"))
    {
        const dictionary& c = d.subDict("calibration");
        targetU_ = c.get<scalar>("meanVelocity");
        interval_ = c.getOrDefault<scalar>("interval", 0.05);
        relaxation_ = c.getOrDefault<scalar>("relaxation", 0.5);
        const dictionary& props = dem.properties();
        until_ =
            props.found("injection")
          ? props.subDict("injection").getOrDefault<scalar>("startTime", 0)
          : GREAT;
        c.readIfPresent("until", until_);

        if (!isA<totalPressureFvPatchScalarField>(p.boundaryField()[patchi_]))
        {
            FatalIOErrorInFunction(c)
                << "monitor.calibration adjusts the total pressure p0 of patch '"
                << mesh_.boundaryMesh()[patchi_].name() << "', but in "
                << p.objectPath() << " that patch is of type '"
                << p.boundaryField()[patchi_].type() << "'; it must be"
                << " 'totalPressure' (or remove 'calibration')" << nl
                << exit(FatalIOError);
        }
        if (mesh_.time().value() < until_)
        {
            Info<< "Calibration: adjusting the total pressure of patch '"
                << mesh_.boundaryMesh()[patchi_].name() << "' for a mean"
                << " velocity of " << targetU_ << " m/s until t = " << until_
                << " s" << nl << endl;
        }
    }
}


// * * * * * * * * * * * * * * * Member Functions  * * * * * * * * * * * * * //

bool Foam::plugMonitor::update
(
    const surfaceScalarField& alphaPhi,
    volScalarField& p,
    const dimensionedScalar& rho
)
{
    if (!active_)
    {
        return false;
    }
    const Time& runTime = mesh_.time();
    const scalar t = runTime.value();

    const scalar Q = mag(gSum(alphaPhi.boundaryField()[patchi_]));
    const scalar A = gSum(mesh_.magSf().boundaryField()[patchi_]);
    const scalar U = Q/max(A, VSMALL);

    scalar dp = 0;
    if (upstreami_ >= 0)
    {
        auto areaAverage = [&](label patchi)
        {
            const scalarField& magSf = mesh_.magSf().boundaryField()[patchi];
            return gSum(p.boundaryField()[patchi]*magSf)/max(gSum(magSf), VSMALL);
        };
        dp = rho.value()*(areaAverage(upstreami_) - areaAverage(downstreami_));
    }

    if (targetU_ > 0 && t <= until_ + 0.5*runTime.deltaTValue())
    {
        calibrate(p, U, rho.value());
    }

    RdemFlowSample sample;
    sample.time = t;
    sample.mean_velocity = U;
    sample.flow_rate = Q;
    sample.pressure_drop = dp;
    const RdemMonitorReport r = dem_.monitor(sample);

    if (r.newly_blocked)
    {
        Info<< nl << "BLOCKED: the mean velocity, averaged over the monitor"
            << " window, fell to " << r.smoothed_velocity << " m/s, below "
            << "the set fraction of " << r.reference_velocity << " m/s before"
            << " injection, at t = " << t << " s: blockage time "
            << r.blockage_time << " s after the start of injection"
            << " (postProcessing/plugMonitor/summary.json)" << nl << endl;
    }

    const scalar wall =
        std::chrono::duration<double>
        (
            std::chrono::steady_clock::now() - wallStart_
        ).count();
    const bool last = r.stop || runTime.value() >= runTime.endTime().value() - 0.5*runTime.deltaTValue();
    // The master's clock decides for every rank (the figures of a
    // decomposed DEM are summed over the ranks, which must all ask)
    bool report = (wall - lastProgress_ >= r.progress_interval || last);
    Pstream::scatter(report);
    if (report)
    {
        // The pace of the last interval: particles make the injection
        // phase far slower than the fluid-only start-up.
        const scalar pace = (wall - lastProgress_)/max(t - lastProgressTime_, VSMALL);
        lastProgress_ = wall;
        lastProgressTime_ = t;
        const scalar t0 = runTime.startTime().value();
        const scalar tEnd = runTime.endTime().value();
        const scalar done = (t - t0)/max(tEnd - t0, VSMALL);
        const RdemStats s = dem_.stats();
        // Figures to 4 significant digits; the percentage is of the
        // smoothed velocity (the one the blockage test uses), printed too.
        const auto sig4 = [](const scalar x)
        {
            std::ostringstream os;
            os << std::setprecision(4) << x;
            return os.str();
        };
        Info<< "Progress: t = " << runTime.timeName().c_str() << " s of "
            << sig4(tEnd).c_str() << " ("
            << label(100*done) << " %), " << s.n_particles << " particles ("
            << r.deposited << " deposited), mean velocity "
            << sig4(U).c_str() << " m/s";
        if (r.reference_velocity > 0)
        {
            Info<< ", smoothed " << sig4(r.smoothed_velocity).c_str()
                << " m/s = " << label(100*r.smoothed_velocity/r.reference_velocity + 0.5)
                << " % of the " << sig4(r.reference_velocity).c_str()
                << " m/s before injection";
        }
        if (upstreami_ >= 0)
        {
            Info<< ", pressure drop " << sig4(dp).c_str() << " Pa";
        }
        Info<< ", wall " << label(wall) << " s";
        if (done > 0 && done < 1)
        {
            Info<< ", about " << label(pace*(tEnd - t)) << " s to go";
        }
        Info<< endl;
    }

    if (r.stop)
    {
        Info<< "Stopping: blocked (monitor.stopWhenBlocked); writing the"
            << " last state at t = " << t << " s" << endl;
    }
    return r.stop != 0;
}


// ************************************************************************* //
