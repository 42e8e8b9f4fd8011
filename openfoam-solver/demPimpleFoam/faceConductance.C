/*---------------------------------------------------------------------------*\
    demPimpleFoam: CFD-DEM coupling of OpenFOAM v1912 with the rust-dem library.
    License: GPL-3.0-or-later (as OpenFOAM).
\*---------------------------------------------------------------------------*/

#include "faceConductance.H"

// * * * * * * * * * * * * * * * Static Data Members * * * * * * * * * * * * //

const Foam::Enum<Foam::faceConductance::scheme>
Foam::faceConductance::schemeNames
({
    { scheme::linear, "linear" },
    { scheme::harmonic, "harmonic" },
});


// * * * * * * * * * * * * * * * * Constructors  * * * * * * * * * * * * * * //

Foam::faceConductance::faceConductance
(
    const dictionary& couplingDict,
    const volScalarField& alpha,
    const surfaceScalarField& alphaf,
    volVectorField& U,
    const surfaceScalarField& phi,
    const surfaceScalarField& alphaPhi,
    const volScalarField& p
)
:
    scheme_(scheme::linear),
    alpha_(alpha),
    alphaf_(alphaf),
    U_(U),
    phi_(phi),
    alphaPhi_(alphaPhi),
    p_(p)
{
    const word name
    (
        couplingDict.getOrDefault<word>("faceConductance", schemeNames[scheme_])
    );
    if (!schemeNames.found(name))
    {
        FatalIOErrorInFunction(couplingDict)
            << "coupling.faceConductance '" << name << "' is not one of "
            << schemeNames << nl << exit(FatalIOError);
    }
    scheme_ = schemeNames[name];

    if (!harmonic())
    {
        return;
    }

    const fvMesh& mesh = U.mesh();
    ITstream& ddtIs = mesh.ddtScheme("ddt(" + alpha.name() + ',' + U.name() + ')');
    const token ddtScheme(ddtIs);
    if (!ddtScheme.isWord() || ddtScheme.wordToken() != "Euler")
    {
        FatalErrorInFunction
            << "system/fvSchemes: ddtSchemes gives '" << ddtScheme
            << "' for ddt(" << alpha.name() << ',' << U.name() << ");"
            << " coupling.faceConductance harmonic supports only Euler"
            << exit(FatalError);
    }

    // Until the first pressure solution: the Gauss gradient
    gradpFaces_.reset
    (
        new volVectorField
        (
            IOobject
            (
                "gradpFaces",
                mesh.time().timeName(),
                mesh,
                IOobject::NO_READ,
                IOobject::NO_WRITE
            ),
            fvc::grad(p)
        )
    );
}


// * * * * * * * * * * * * * * * Member Functions  * * * * * * * * * * * * * //

Foam::tmp<Foam::surfaceScalarField>
Foam::faceConductance::kf(const volScalarField& rAU) const
{
    if (harmonic())
    {
        return 1.0/linearInterpolate(1.0/(sqr(alpha_)*rAU));
    }
    return sqr(alphaf_)*fvc::interpolate(rAU);
}


Foam::tmp<Foam::surfaceScalarField> Foam::faceConductance::phiHbyA
(
    const volVectorField& HbyA,
    const volScalarField& rAU,
    const surfaceScalarField& kf
) const
{
    if (!harmonic())
    {
        // pimpleFoam's, with the Rhie-Chow ddt correction of the interstitial
        // velocity weighted by the face conductance of phi, alphaf rAUf
        return fvc::flux(HbyA) + alphaf_*fvc::interpolate(rAU)*fvc::ddtCorr(U_, phi_);
    }

    // Rhie-Chow ddt correction (Euler, checked in the constructor), written
    // for the superficial flux. The cells' old-time part of alpha HbyA,
    // mP alpha_o U_o/dt with mP = alpha rAU, is replaced on the faces by the
    // old face flux, mf alphaPhi_o/dt, with mf = kf/alphah and alphah the
    // harmonic mean of alpha. In a steady fixed bed this gives
    //     alphaPhi = -snGrad(p)/(1/kf - 1/(alphah dt))
    //              = -snGrad(p)/mean over the two half cells of Ksl/(rho alpha^2),
    // the drag resistances in series, independent of the time step.
    // (OpenFOAM's fvc::ddtCorr(U, phi) mixes the interstitial phi with the
    // interpolated cell velocities; in a packed bed it left the interior rows
    // carrying 0.75-0.85 of the inflow.) In a drag-dominated cell
    // (Ksl dt/rho >> alpha) the old-time part is only the fraction
    // alpha/(alpha + Ksl dt/rho) of the flux, so the correction is small
    // there; where the drag is weak (an empty cell) it carries the whole old
    // flux and would let the cell velocities drift from the face fluxes
    // (nothing else ties them there). It is therefore weighted by the drag's
    // share of the cell balance, 1 - alpha rAU/dt = (Ksl/rho) rAU
    // (interpolated): full in a packed bed, none in clear fluid, where the
    // predictor is the plain interpolation of the cells' alpha HbyA.
    const dimensionedScalar rDeltaT(1.0/U_.mesh().time().deltaT());
    surfaceScalarField alphaPhiDdtCorr
    (
        "alphaPhiDdtCorr",
        max(1.0 - rDeltaT*linearInterpolate(alpha_*rAU), scalar(0))
       *rDeltaT
       *(
            kf*linearInterpolate(1.0/alpha_)*alphaPhi_.oldTime()
          - fvc::flux(alpha_*rAU*alpha_.oldTime()*U_.oldTime())
        )
    );
    // None on the domain's boundary: its flux is set by the boundary
    // conditions (constrainHbyA, constrainPressure)
    forAll(alphaPhiDdtCorr.boundaryField(), patchi)
    {
        if (!alphaPhiDdtCorr.boundaryField()[patchi].coupled())
        {
            alphaPhiDdtCorr.boundaryFieldRef()[patchi] = 0;
        }
    }

    // Interstitial flux predictor: alphaPhi = alphaf phi
    return (fvc::flux(alpha_*HbyA) + alphaPhiDdtCorr)/alphaf_;
}


void Foam::faceConductance::correctU
(
    const volVectorField& HbyA,
    const volScalarField& rAU,
    const surfaceScalarField& phiHbyA,
    const surfaceScalarField& kf
)
{
    if (!harmonic())
    {
        U_ = HbyA - rAU*alpha_*fvc::grad(p_);
        return;
    }

    // The cell velocity from the pressure-driven part of the face fluxes,
    // U = HbyA + reconstruct(alphaPhi - alphaPhiHbyA)/alpha, not from the
    // Gauss gradient of p: with the harmonic kf the face pressure between a
    // dense and a loose cell is not the linear mean of theirs, and
    // -rAU alpha grad(p) would give the dense cell too little velocity and
    // the loose one (and an empty cell above it) several times the inflow.
    // In a uniform field on an orthogonal mesh both forms agree.
    U_ = HbyA + fvc::reconstruct(alphaPhi_ - alphaf_*phiHbyA)/alpha_;

    // For the particles: the cell gradient that drives the same pressure
    // fluxes through the cell's own conductance kP,
    // reconstruct(kf snGrad(p) |Sf|)/kP. The Gauss gradient (linear face
    // values) puts in a loose cell beside a dense one part of the dense half
    // cell's drop: several times its own gradient.
    gradpFaces_.ref() =
        fvc::reconstruct(kf*fvc::snGrad(p_)*U_.mesh().magSf())
       /(sqr(alpha_)*rAU);
}


Foam::tmp<Foam::volVectorField> Foam::faceConductance::gradp() const
{
    if (harmonic())
    {
        return gradpFaces_();
    }
    return fvc::grad(p_);
}


// ************************************************************************* //
