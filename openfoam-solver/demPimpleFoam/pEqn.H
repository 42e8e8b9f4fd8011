volScalarField rAU(1.0/UEqn.A());
volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p));

// Face conductance kf of the superficial flux alphaPhi = alpha U & Sf, as
// pimpleFoam (linear interpolation, fvc::ddtCorr) unless
// coupling { faceConductance harmonic; } (createFields.H). A cell's
// momentum balance gives alpha U = alpha HbyA - kP grad p with kP =
// alpha^2 rAU [s]. Between two cell centres the flux passes through half of
// each cell in series: the resistances 1/k add, so the face takes the
// harmonic mean 1/kf = (1/kP + 1/kN)/2 (exact for a 1D steady flow on a
// uniform mesh). A linear mean lets a dense cell beside a loose one (the
// drag goes as about alpha^-4.7) pass the flux of the loose one: the top row
// of a packed bed then carries half its share of the drop. Where alpha and
// Ksl are uniform both means agree.
surfaceScalarField kf("kf", sqr(voidfractionf)*fvc::interpolate(rAU));
surfaceScalarField phiHbyA
(
    "phiHbyA",
    fvc::flux(HbyA) + voidfractionf*fvc::interpolate(rAU)*fvc::ddtCorr(U, phi)
);

if (harmonicConductance)
{
    kf = 1.0/linearInterpolate(1.0/(sqr(voidfraction)*rAU));

    // Rhie-Chow ddt correction (Euler, checked in createFields.H), written for
    // the superficial flux. The cells' old-time part of alpha HbyA,
    // mP alpha_o U_o/dt with mP = alpha rAU, is replaced on the faces by the old
    // face flux, mf alphaPhi_o/dt, with mf = kf/alphah and alphah the harmonic
    // mean of alpha. In a steady fixed bed this gives
    //     alphaPhi = -snGrad(p)/(1/kf - 1/(alphah dt))
    //              = -snGrad(p)/mean over the two half cells of Ksl/(rho alpha^2),
    // the drag resistances in series, independent of the time step. (OpenFOAM's
    // fvc::ddtCorr(U, phi) mixes the interstitial phi with the interpolated cell
    // velocities; in a packed bed it left the interior rows carrying 0.75-0.85
    // of the inflow.) In a drag-dominated cell (Ksl dt/rho >> alpha) the
    // old-time part is only the fraction alpha/(alpha + Ksl dt/rho) of the flux,
    // so the correction is small there; where the drag is weak (an empty cell)
    // it carries the whole old flux and would let the cell velocities drift from
    // the face fluxes (nothing else ties them there). It is therefore weighted by
    // the drag's share of the cell balance, 1 - alpha rAU/dt =
    // (Ksl/rho) rAU (interpolated): full in a packed bed, none in clear fluid,
    // where the predictor is the plain interpolation of the cells' alpha HbyA.
    const dimensionedScalar rDeltaT(1.0/runTime.deltaT());
    surfaceScalarField alphaPhiDdtCorr
    (
        "alphaPhiDdtCorr",
        max(1.0 - rDeltaT*linearInterpolate(voidfraction*rAU), scalar(0))
       *rDeltaT
       *(
            kf*linearInterpolate(1.0/voidfraction)*alphaPhi.oldTime()
          - fvc::flux(voidfraction*rAU*voidfraction.oldTime()*U.oldTime())
        )
    );
    // None on the domain's boundary: its flux is set by the boundary conditions
    // (constrainHbyA, constrainPressure)
    forAll(alphaPhiDdtCorr.boundaryField(), patchi)
    {
        if (!alphaPhiDdtCorr.boundaryField()[patchi].coupled())
        {
            alphaPhiDdtCorr.boundaryFieldRef()[patchi] = 0;
        }
    }

    // Interstitial flux predictor (harmonic): alphaPhi = voidfractionf*phi
    phiHbyA = (fvc::flux(voidfraction*HbyA) + alphaPhiDdtCorr)/voidfractionf;
}

if (p.needReference())
{
    adjustPhi(phiHbyA, U, p);
}

// -alpha grad p in the momentum equation: the face coefficient of grad p in
// the interstitial flux phi
surfaceScalarField Dp("Dp", kf/voidfractionf);

// Update the pressure BCs to ensure flux consistency
constrainPressure(p, U, phiHbyA, Dp);

while (pimple.correctNonOrthogonal())
{
    // d(alpha)/dt + div(alphaf phi) = 0 with phi = phiHbyA - Dp snGrad(p) |Sf|
    fvScalarMatrix pEqn
    (
        fvm::laplacian(voidfractionf*Dp, p)
     ==
        ddtVoidfraction + fvc::div(voidfractionf*phiHbyA)
    );

    pEqn.setReference(pRefCell, pRefValue);

    pEqn.solve(mesh.solver(p.select(pimple.finalInnerIter())));

    if (pimple.finalNonOrthogonalIter())
    {
        phi = phiHbyA - pEqn.flux()/voidfractionf;
    }
}

alphaPhi = voidfractionf*phi;

#include "continuityErrs.H"

p.relax();

// The cell velocity from the pressure-driven part of the face fluxes,
// U = HbyA + reconstruct(alphaPhi - alphaPhiHbyA)/alpha, not from the Gauss
// gradient of p: with the harmonic kf the face pressure between a dense and
// a loose cell is not the linear mean of theirs, and -rAU alpha grad(p)
// would give the dense cell too little velocity and the loose one (and an
// empty cell above it) several times the inflow. In a uniform field on an
// orthogonal mesh both forms agree.
if (harmonicConductance)
{
    U = HbyA + fvc::reconstruct(alphaPhi - voidfractionf*phiHbyA)/voidfraction;

    // For the particles (demCoupling::evolve): the cell gradient that drives
    // the same pressure fluxes through the cell's own conductance kP,
    // reconstruct(kf snGrad(p) |Sf|)/kP. The Gauss gradient (linear face
    // values) puts in a loose cell beside a dense one part of the dense
    // half cell's drop: several times its own gradient.
    gradpFaces.ref() =
        fvc::reconstruct(kf*fvc::snGrad(p)*mesh.magSf())
       /(sqr(voidfraction)*rAU);
}
else
{
    U = HbyA - rAU*voidfraction*fvc::grad(p);
}
U.correctBoundaryConditions();
