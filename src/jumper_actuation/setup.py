"""ament_python package jumper_actuation (see package.xml)."""
import os
from glob import glob

from setuptools import find_packages, setup

package_name = 'jumper_actuation'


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
    description='NiTi SMA laws, SMA driver nodes and the snap/reset sequencer.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'sma_driver = jumper_actuation.nodes.sma_driver_node:main',
            'sequencer = jumper_actuation.nodes.sequencer_node:main',
            'jumper = jumper_actuation.commander.cli:main',
        ],
    },
)
