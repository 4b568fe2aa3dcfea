"""``c3po recipes [NAME [key=value ...]]``: list the recipes, or print one resolved."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "recipes",
        help="list the available recipes, or show one resolved",
        description="Without NAME: list the shipped recipes (name and description). With NAME: "
        "print the recipe resolved with the given overrides, as `c3po train` would run it.",
    )
    p.add_argument("name", nargs="?", help="recipe name or path to a recipe .yaml")
    p.add_argument("overrides", nargs="*", metavar="key=value", help="recipe overrides")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from c3po.commands.output import emit_json
    from c3po.train.recipe import available_recipes, load_recipe, to_dict, to_yaml

    if args.name is None:
        if args.overrides:
            from c3po.utils.errors import C3POError

            raise C3POError("overrides need a recipe name: c3po recipes NAME key=value ...")
        recipes = available_recipes()
        width = max((len(n) for n in recipes), default=4)
        print(f"{'RECIPE':<{width}}  DESCRIPTION")
        for name, desc in recipes.items():
            print(f"{name:<{width}}  {desc}")
        if args.json:
            emit_json({"recipes": recipes})
        return 0
    recipe = load_recipe(args.name, args.overrides)
    print(to_yaml(recipe), end="")
    if args.json:
        emit_json(to_dict(recipe))
    return 0
