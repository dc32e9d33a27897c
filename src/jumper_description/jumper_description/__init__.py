"""jumper_description: the validated, immutable design description of the bistable jumper."""
from jumper_description.design.description import (  # noqa: F401
    Description,
    DescriptionError,
    build_description,
    default_description_path,
    load_description,
    parse_overrides,
)
