"""ament_python package jumper_analysis (see package.xml)."""
import os
from glob import glob

from setuptools import find_packages, setup

package_name = 'jumper_analysis'


def share_tree(folder):
    """data_files entries installing ./folder/** into share/<pkg>/folder/**."""
    entries = {}
    for path in glob(os.path.join(folder, '**', '*'), recursive=True):
        if os.path.isfile(path):
            target = os.path.join('share', package_name, os.path.dirname(path))
            entries.setdefault(target, []).append(path)
    return sorted(entries.items())


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        *share_tree('config'),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='jumper maintainers',
    maintainer_email='maintainers@jumper.invalid',
    description='Contact force, liftoff, jump height, reports, sweeps, bags, plots.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'report = jumper_analysis.design.report:main',
            'sweep = jumper_analysis.design.sweep:main',
            'optimize = jumper_analysis.design.optimize:main',
            'analysis_node = jumper_analysis.nodes.analysis_node:main',
            'recorder = jumper_analysis.bags.recorder:main',
            'player = jumper_analysis.bags.player:main',
            'analyze_bag = jumper_analysis.bags.analyze:main',
            'bag_info = jumper_analysis.bags.info:main',
        ],
    },
)
