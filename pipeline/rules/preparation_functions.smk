# Functions of the preparation rules (preparation.smk): params and resources from the config.


def prep_params(wildcards):
    return preparation_study.config_blocks(config)


def prep_target(wildcards):
    return preparation_study.target_of(config, wildcards.recipe, wildcards.label)


def prep_resource(name, key, default):
    return PREP.get("resources", {}).get(name, {}).get(key, default)
