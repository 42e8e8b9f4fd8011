/*---------------------------------------------------------------------------*\
    demPimpleFoam: CFD-DEM coupling of OpenFOAM v1912 with the rust-dem library.
    License: GPL-3.0-or-later (as OpenFOAM).

Class
    Foam::faceConductance

Description
    The face conductance kf of the pressure equation (pEqn.H), picked by the
    keyword faceConductance of the 'coupling' dictionary of
    constant/demProperties:

    - linear (default): pimpleFoam's, kf = alphaf^2 interpolate(rAU), with
      OpenFOAM's Rhie-Chow ddtCorr, and the particles take the Gauss
      gradient of p;
    - harmonic: for packed beds. A cell's momentum balance gives
      alpha U = alpha HbyA - kP grad p with kP = alpha^2 rAU [s]. Between two
      cell centres the flux passes through half of each cell in series: the
      resistances 1/k add, so the face takes the harmonic mean
      1/kf = (1/kP + 1/kN)/2 (exact for a 1D steady flow on a uniform mesh).
      A linear mean lets a dense cell beside a loose one (the drag goes as
      about alpha^-4.7) pass the flux of the loose one: the top row of a
      packed bed then carries half its share of the drop. Where alpha and
      Ksl are uniform both means agree. Needs the Euler ddt scheme.

    \verbatim
    coupling
    {
        faceConductance harmonic;   // linear | harmonic
    }
    \endverbatim

SourceFiles
    faceConductance.C

\*---------------------------------------------------------------------------*/

#ifndef faceConductance_H
#define faceConductance_H

#include "fvCFD.H"
#include "Enum.H"

namespace Foam
{

/*---------------------------------------------------------------------------*\
                       Class faceConductance Declaration
\*---------------------------------------------------------------------------*/

class faceConductance
{
public:

    //- How the face conductance is interpolated from the cells
    enum class scheme { linear, harmonic };

    //- Their keywords
    static const Enum<scheme> schemeNames;


private:

    // Private data

        scheme scheme_;

        //- Fluid volume fraction alpha and its face interpolate
        const volScalarField& alpha_;
        const surfaceScalarField& alphaf_;

        //- Interstitial velocity and flux, superficial flux alphaPhi
        volVectorField& U_;
        const surfaceScalarField& phi_;
        const surfaceScalarField& alphaPhi_;

        const volScalarField& p_;

        //- Harmonic: the pressure gradient for the particles, consistent
        //  with the face fluxes (set by correctU); null when linear
        autoPtr<volVectorField> gradpFaces_;


public:

    // Constructors

        //- Read faceConductance from the coupling dictionary
        faceConductance
        (
            const dictionary& couplingDict,
            const volScalarField& alpha,
            const surfaceScalarField& alphaf,
            volVectorField& U,
            const surfaceScalarField& phi,
            const surfaceScalarField& alphaPhi,
            const volScalarField& p
        );

        //- No copy
        faceConductance(const faceConductance&) = delete;
        void operator=(const faceConductance&) = delete;


    // Member Functions

        bool harmonic() const { return scheme_ == scheme::harmonic; }

        //- Face conductance kf of the superficial flux alphaPhi [s]
        tmp<surfaceScalarField> kf(const volScalarField& rAU) const;

        //- Interstitial flux predictor phiHbyA
        tmp<surfaceScalarField> phiHbyA
        (
            const volVectorField& HbyA,
            const volScalarField& rAU,
            const surfaceScalarField& kf
        ) const;

        //- The cell velocity once the pressure equation has set the fluxes
        //  (and, harmonic, the particles' pressure gradient)
        void correctU
        (
            const volVectorField& HbyA,
            const volScalarField& rAU,
            const surfaceScalarField& phiHbyA,
            const surfaceScalarField& kf
        );

        //- The pressure gradient handed to the particles
        tmp<volVectorField> gradp() const;
};


} // End namespace Foam

#endif

// ************************************************************************* //
