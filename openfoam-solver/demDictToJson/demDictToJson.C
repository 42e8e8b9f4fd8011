/*---------------------------------------------------------------------------*\
    demPimpleFoam: CFD-DEM coupling of OpenFOAM v1912 with the rust-dem library.
    License: GPL-3.0-or-later (as OpenFOAM).

Application
    demDictToJson

Description
    Reads an OpenFOAM dictionary file with OpenFOAM's own reader (#include,
    $var, ${var}, $..var, $:a.b, #eval, #inputMode, regular-expression
    keywords, merged sub-dictionaries) and prints the expanded tree as JSON
    (see dictToJson.H). rust-dem reads its settings and the case files it
    needs through this utility, so that the solver and the rust-dem command
    see the same settings.

    \verbatim
    demDictToJson CASE/constant/demProperties
    \endverbatim

    Exit status 0 with the JSON on stdout; 1 with OpenFOAM's message (file
    and line) on stderr when the file cannot be read or parsed; 2 on a
    wrong command line.

\*---------------------------------------------------------------------------*/

#include "dictToJson.H"
#include "IFstream.H"
#include "OSspecific.H"
#include "error.H"
#include "uncollatedFileOperation.H"

#include <iostream>
#include <regex>

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

int main(int argc, char* argv[])
{
    using namespace Foam;

    // The JSON alone on stdout: OpenFOAM's own messages (Info, Warning, as
    // "PWD is invalid" when the caller's PWD is stale) go through std::cout,
    // which is pointed at stderr; the JSON is written to the real stdout.
    std::ostream json(std::cout.rdbuf());
    std::cout.rdbuf(std::cerr.rdbuf());

    if (argc != 2 || argv[1][0] == '-')
    {
        std::cerr
            << "usage: demDictToJson FILE\n"
            << "    prints the OpenFOAM dictionary FILE, expanded, as JSON\n";
        return 2;
    }

    fileName file(argv[1]);
    file.toAbsolute();
    if (!isFile(file))
    {
        std::cerr << "cannot read dictionary file " << file
            << ": no such file\n";
        return 1;
    }

    // $FOAM_CASE and <case> in #include lines: the case of
    // CASE/constant/FILE or CASE/system/FILE
    if (getEnv("FOAM_CASE").empty())
    {
        setEnv("FOAM_CASE", file.path().path(), true);
    }

    // The JSON alone on stdout: a quiet file handler (the default one
    // announces itself there)
    autoPtr<fileOperation> handler
    (
        new fileOperations::uncollatedFileOperation(false)
    );
    fileHandler(handler);

    FatalError.throwExceptions();
    FatalIOError.throwExceptions();
    try
    {
        IFstream is(file);
        // With the header kept: OpenFOAM reads a case's dictionary only
        // with one (the solver refuses it without), so does this reader.
        dictionary dict(is, true);
        if (!dict.isDict("FoamFile"))
        {
            std::cerr << file << ": no FoamFile header; OpenFOAM reads a"
                << " dictionary file only with one, e.g. FoamFile { version"
                << " 2.0; format ascii; class dictionary; object "
                << file.name() << "; }\n";
            return 1;
        }
        dict.remove("FoamFile");
        json << dictToJson(file)(dict);
        json.flush();
    }
    catch (const IOerror& e)
    {
        // FILE line N, dictionary 'a/b': message (as rust-dem words it)
        std::cerr << e.ioFileName();
        const label line = e.ioStartLineNumber();
        if (line > 0)
        {
            std::cerr << " line " << line;
            std::smatch key;
            const std::string msg = e.message();
            std::regex_search(msg, key, std::regex("keyword '([^']+)'"));
            const std::string scope = dictToJson::scopeAt
            (
                fileName(e.ioFileName()),
                line,
                key.size() > 1 ? key[1].str() : ""
            );
            if (!scope.empty())
            {
                std::cerr << ", dictionary '" << scope << "'";
            }
        }
        std::cerr << ": " << e.message() << '\n';
        return 1;
    }
    catch (const error& e)
    {
        std::cerr << file << ": " << e.message() << '\n';
        return 1;
    }

    return 0;
}


// ************************************************************************* //
