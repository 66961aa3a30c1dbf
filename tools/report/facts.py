"""What the solver defines and the report needs, read from the binary (`greenmps facts`), so
that no rule of the C++ is copied here: SPEC §3's site, the slats' default sense, the decks."""
import json
import subprocess

from . import ReportError

# The site keys the report reads by name (the others it only compares): b0 for the
# quasi-static impulse, deck_height for the site table's deck as built.
READ_BY_NAME = {"b0", "deck_height"}


class Facts:
    """The one JSON object `greenmps facts [RUN_DIR...]` prints:

      green_water_defaults  {key: value [m]}: the site of the paper's case (SPEC §3;
                            GreenWaterConfig's defaults), h0, resolution and the protection
                            apart, which are no site key. A run whose [green_water] differs in
                            any of them is a site variant; a key an older provenance.json
                            lacks had its default.
      slat_angle            {"horizontal": deg, "vertical": deg}: a grating's default slat
                            angle per orientation (the sense of the paper's 45° slats).
      runs                  {RUN_DIR as given: {"as_built": {"deck_height": m, ...}}}: the
                            geometry as the builder places it in the particles, from the run
                            folder's provenance.json green_water and case.toml; asked only for
                            the runs whose provenance.json does not record it.
    """

    def __init__(self, doc, source="the facts"):
        try:
            self.site_defaults = {k: float(v) for k, v in doc["green_water_defaults"].items()}
            self.slat_angle = {k: float(v) for k, v in doc["slat_angle"].items()}
            self.runs = dict(doc.get("runs") or {})
        except (KeyError, TypeError, AttributeError, ValueError) as exc:
            raise ReportError(f"{source}: not the object the report reads (green_water_defaults, "
                              f"slat_angle, runs): {type(exc).__name__} {exc}") from None
        missing = sorted(READ_BY_NAME - set(self.site_defaults))
        if missing:
            raise ReportError(f"{source}: green_water_defaults lacks {', '.join(missing)}")

    def as_built(self, folder):
        """{"deck_height": m, ...} of a run folder as asked for; {} when not given."""
        return (self.runs.get(folder) or {}).get("as_built") or {}


def from_binary(greenmps):
    """A facts provider: folders -> Facts, from one run of `GREENMPS facts FOLDER...`."""
    def provide(folders):
        command = [greenmps, "facts", *folders]
        try:
            proc = subprocess.run(command, capture_output=True, text=True, check=False)
        except OSError as exc:
            raise ReportError(f"cannot run the greenmps binary {greenmps} "
                              f"({exc.strerror or exc}): the report reads the solver's facts "
                              "from `greenmps facts`; give the binary with --greenmps") from None
        where = f"`{greenmps} facts`"
        if proc.returncode != 0:
            raise ReportError(f"{where} failed (exit {proc.returncode}): "
                              f"{proc.stderr.strip() or 'no message'}")
        try:
            doc = json.loads(proc.stdout)
        except json.JSONDecodeError as exc:
            raise ReportError(f"{where} printed no JSON object ({exc})") from None
        return Facts(doc, where)
    return provide


def fixed(doc):
    """A facts provider that gives Facts(doc) whatever the folders: for tests, and for facts
    saved from an earlier `greenmps facts`."""
    return lambda folders: Facts(doc)
