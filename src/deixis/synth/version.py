"""The generator's version, in a module of its own: the package's ``__init__`` exposes it without loading
the generator, and the generator stamps it into every dataset it writes."""

#: The version each distribution stamps into its datasets, bumped whenever that distribution's output changes
#: (so that a cached copy is regenerated). The paper distribution is frozen at 5: its tables and every result
#: measured on it rest on those bytes. The sphere distribution (elevations all around, skewed strokes) is 6, the sighting
#: distribution (the paper's movements with sighting apexes) 7.
DISTRIBUTION_VERSIONS = {"paper": 5, "sphere": 6, "sighting": 7}
#: The paper distribution's version: the default dataset's.
GENERATOR_VERSION = DISTRIBUTION_VERSIONS["paper"]
