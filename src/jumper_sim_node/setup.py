"""ament_python package jumper_sim_node (see package.xml)."""
import os
from glob import glob

from setuptools import find_packages, setup

package_name = 'jumper_sim_node'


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
        *share_tree('layouts'),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='jumper maintainers',
    maintainer_email='maintainers@jumper.invalid',
    description='Structure simulator: pseudo-rigid 1-DOF and nonlinear beam models.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'sim_node = jumper_sim_node.node.sim_node:main',
        ],
    },
)
